"""One blocking call run on a worker thread, polled from Blender's main thread.

The Generate operator starts a BackgroundCall for the HTTP request and polls
it from its modal timer (or, headless, waits for it), so Blender's UI never
blocks on the network. bpy is never touched on the worker thread. poll() and
wait() are for the one thread that started the call.
"""

import queue
import threading


class BackgroundCall:
    """Runs function(*args) on a daemon thread; the result or the exception."""

    def __init__(self, function, *args):
        self._results = queue.Queue(maxsize=1)
        self._outcome = None

        def run():
            try:
                self._results.put((function(*args), None))
            except Exception as error:  # handed to the main thread as it is
                self._results.put((None, error))

        self._thread = threading.Thread(target=run, name="mugl-request",
                                        daemon=True)
        self._thread.start()

    def poll(self):
        """None while running, else (result, exception or None)."""
        if self._outcome is None:
            try:
                self._outcome = self._results.get_nowait()
            except queue.Empty:
                return None
        return self._outcome

    def wait(self, timeout_s):
        """Blocks up to timeout_s; then as poll()."""
        if self._outcome is None:
            try:
                self._outcome = self._results.get(timeout=timeout_s)
            except queue.Empty:
                return None
        return self._outcome
