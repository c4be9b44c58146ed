#!/usr/bin/python3
"""HTTP edge probe: shows that mugl-server's HTTP/JSON port cannot be starved.

It starts its own mugl-server (loopback, port 0 everywhere, --http_address
127.0.0.1:0) on the given checkpoint, waits for GET /readyz, and then runs
three scenarios against the HTTP port, one after the other:

  A  starvation: 5,000 idle connections (connected, nothing sent) and 1,000
     that trickle a request head (the request line, then one header line a
     second, never finished) are held open, re-opened when the server closes
     them (bounded), while 100 sequential generate requests (count 2, fresh
     connection each) are paced across a 15 s window that starts 1 s after
     both populations are open. Checks: all 100 answered 200 with 2 motions;
     latency p99 < 50 ms (a timed-out request counts as the time waited;
     after 3 timeouts in a row the server is starved and the rest is
     skipped).
  B  burst: 1,000 connections at once, each asking for 256 upsampled motions
     of a two-person class. Checks: every connection gets a complete 200
     stream (256 NDJSON motions, chunked framing properly terminated) or a
     429/503 with a JSON error object; zero resets / unexpected EOFs /
     connection errors; zero other outcomes; at least one complete stream.
  C  bad clients: a 10 MB Content-Length is refused 413 within 2 s while
     most of the body is unsent; garbage bytes get 400; a body shorter than
     its Content-Length gets 408/400 or a clean close within the server's
     request timeout; a slow reader (reads nothing for 5 s) and a mid-stream
     disconnect (2 motions, then close) do not delay normal requests sent
     meanwhile (each < 1 s).

Throughout, the server's VmRSS is sampled every 100 ms: max - idle must stay
<= 100 MiB, idle being measured after a warm-up (a count-2 call and one of
64 upsampled motions, the model's largest batch by default). At the end the server must still answer /readyz 200.

The probe raises its own RLIMIT_NOFILE soft limit to the hard limit (the
server inherits it) and shrinks the held populations if either process's
limit would not fit them; the report says so. Only the standard library of
Python 3.11 is used; only 127.0.0.1 is contacted.

Run (full sizes, about 1 to 3 minutes):
  /usr/bin/python3 tests/integration/http_edge_probe.py \\
      --server build/server/mugl-server \\
      --checkpoint weights/mugl-official-199.mugl [--json OUT.json]
  --quick                 smaller populations (the ctest entry uses it)
  --server-arg=--FLAG=V   extra mugl-server flag (repeatable)
  --request-timeout S     the server's whole-request deadline (default 10)
  --import-from DIR --importer build/tools/mugl-import
                          when --checkpoint is absent, import the published
                          release in DIR (DIR/model_199.pt) to a temp file
  --only A,B,C            run some scenarios only (debugging)

Exit status: 0 every check passed; 1 a check failed (or the server did not
start); 77 skipped (no weights, or the server binary is not built).
"""
from __future__ import annotations

import argparse
import collections
import errno
import heapq
import http.client
import json
import math
import multiprocessing
import os
import re
import resource
import selectors
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

HOST = "127.0.0.1"
SKIPPED_EXIT_CODE = 77
STARTUP_TIMEOUT_S = 90.0
STOP_TIMEOUT_S = 15.0
GENERATE_PATH = "/v1/motions:generate"
RSS_GROWTH_LIMIT_MIB = 100.0
WARM_UP_COUNT = 64            # the upsampled motions of the warm-up call


@dataclass(frozen=True)
class Sizes:
    """How big each scenario is (the full sizes, or --quick's)."""
    idle: int                 # A: idle connections held
    trickle: int              # A: trickling connections held
    sequential: int           # A: sequential normal requests
    window_s: float           # A: the requests are paced across this window
    burst: int                # B: connections opened at once
    burst_count: int          # B: motions asked for by each
    burst_deadline_s: float   # B: hard deadline


FULL = Sizes(idle=5000, trickle=1000, sequential=100, window_s=15.0,
             burst=1000, burst_count=256, burst_deadline_s=120.0)
QUICK = Sizes(idle=1000, trickle=200, sequential=40, window_s=6.0,
              burst=200, burst_count=256, burst_deadline_s=60.0)

# Scenario A's bounds.
A_SETTLE_S = 20.0             # longest wait for the populations to be open
A_RAMP_S = 1.0                # then this, for the server to accept them all
A_EXTRA_S = 30.0              # hard deadline: window + this
A_REQUEST_TIMEOUT_S = 15.0    # http.client timeout of a sequential request
A_GIVE_UP_AFTER_TIMEOUTS = 3  # consecutive timeouts: the server is starved
A_P99_LIMIT_MS = 50.0
A_REOPEN_FACTOR = 4           # re-opens allowed: this many x the populations
A_REOPEN_DELAY_S = 0.1
A_CONNECT_TIMEOUT_S = 10.0    # a held connection still connecting is retried
# Scenario C's bounds.
C_413_WITHIN_S = 2.0
C_NORMAL_LIMIT_S = 1.0
C_SLOW_READER_S = 5.0
C_TIMEOUT_SLACK_S = 1.5       # short body: answered within timeout + this
# File descriptors kept free for everything else, in the probe and server.
PROBE_FD_MARGIN = 128
SERVER_FD_MARGIN = 256


# --------------------------------------------------------------------------
# Small helpers


def now() -> float:
    return time.monotonic()


def percentile(values: list[float], p: float) -> float | None:
    """Nearest-rank percentile (p in 0..100) of values; None when empty."""
    if not values:
        return None
    ordered = sorted(values)
    rank = max(1, math.ceil(p / 100.0 * len(ordered)))
    return ordered[rank - 1]


def rounded(value: float | None, digits: int = 3) -> float | None:
    return None if value is None else round(value, digits)


def fmt_ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.1f}"


def errno_name(e: BaseException) -> str:
    code = getattr(e, "errno", None)
    if code in errno.errorcode:
        return errno.errorcode[code]
    return type(e).__name__


def is_error_object(obj: Any) -> bool:
    """The server's JSON error object, {"code": ..., "message": ...}, bare
    (an error status's body) or nested as {"error": {...}} (the last line of
    a failed stream, docs/http.md)."""
    if isinstance(obj, dict) and isinstance(obj.get("error"), dict):
        obj = obj["error"]
    return (isinstance(obj, dict) and isinstance(obj.get("code"), str)
            and isinstance(obj.get("message"), str))


def parse_error_body(body: bytes) -> dict | None:
    try:
        obj = json.loads(body)
    except ValueError:
        return None
    if not is_error_object(obj):
        return None
    return obj.get("error", obj)


def validate_motion(obj: Any, people: int, upsampled: bool) -> str | None:
    """None if obj is a Motion of `people` people (upsampled or not) whose
    joints array has numFrames x numPeople x numJoints x 3 floats; else what
    is wrong."""
    if not isinstance(obj, dict):
        return "not a JSON object"
    if "error" in obj:
        return f"error line: {json.dumps(obj)[:200]}"
    try:
        frames, n, joints = (int(obj["numFrames"]), int(obj["numPeople"]),
                             int(obj["numJoints"]))
        values = obj["joints"]
    except (KeyError, TypeError, ValueError):
        return "missing numFrames/numPeople/numJoints/joints"
    if n != people:
        return f"numPeople {n}, expected {people}"
    if bool(obj.get("upsampled")) != upsampled:
        return f"upsampled {obj.get('upsampled')}, expected {upsampled}"
    if not isinstance(values, list) or len(values) != frames * n * joints * 3:
        return (f"joints has {len(values) if isinstance(values, list) else '?'}"
                f" values, expected {frames * n * joints * 3}")
    return None


def generate_body(class_name: str, count: int, seed: int,
                  upsample: bool = False) -> bytes:
    request: dict[str, Any] = {"className": class_name, "count": count,
                               "seed": str(seed)}
    if upsample:
        request["upsample"] = True   # GenerateRequest.upsample (proto field 7)
    return json.dumps(request).encode()


def raw_request(port: int, body: bytes) -> bytes:
    """The bytes of a POST /v1/motions:generate with a JSON body, asking the
    server to close the connection after its response."""
    head = (f"POST {GENERATE_PATH} HTTP/1.1\r\n"
            f"Host: {HOST}:{port}\r\n"
            "Content-Type: application/json\r\n"
            "Accept: application/x-ndjson\r\n"
            f"Content-Length: {len(body)}\r\n"
            "Connection: close\r\n\r\n")
    return head.encode() + body


# --------------------------------------------------------------------------
# An incremental HTTP/1.1 response parser over raw sockets, so that a reset
# or a cut stream can be told apart from a complete response.


class BytesSink:
    """Keeps the first `limit` bytes of a body (error bodies are small)."""

    def __init__(self, limit: int = 64 * 1024):
        self.limit = limit
        self.data = bytearray()
        self.size = 0

    def write(self, data: bytes, start: int, end: int) -> None:
        self.size += end - start
        room = self.limit - len(self.data)
        if room > 0:
            self.data += data[start:min(end, start + room)]


class NdjsonSink:
    """Counts the lines of an NDJSON motion stream without keeping it: a
    motion line starts with '{', an error line with '{"error"'. The first
    line is kept whole (to be parsed and validated), every other only by
    its first PREFIX bytes."""

    PREFIX = 4096
    FIRST_LINE_LIMIT = 16 * 1024 * 1024

    def __init__(self) -> None:
        self.size = 0
        self.motion_lines = 0
        self.blank_lines = 0
        self.other_lines = 0
        self.error_lines: list[bytes] = []
        self.first_line: bytes | None = None
        self._first: bytearray | None = bytearray()
        self._prefix = bytearray()

    @property
    def lines(self) -> int:
        return self.motion_lines + len(self.error_lines) + self.other_lines

    @property
    def unterminated(self) -> bool:
        """Whether bytes follow the last newline (a cut last line)."""
        return bool(self._prefix.strip())

    def write(self, data: bytes, start: int, end: int) -> None:
        self.size += end - start
        while start < end:
            newline = data.find(b"\n", start, end)
            stop = end if newline < 0 else newline
            room = self.PREFIX - len(self._prefix)
            if room > 0:
                self._prefix += data[start:min(stop, start + room)]
            if self._first is not None:
                if len(self._first) + stop - start > self.FIRST_LINE_LIMIT:
                    self._first = None
                    self.first_line = b""   # too long to validate
                else:
                    self._first += data[start:stop]
            if newline < 0:
                return
            self._end_line()
            start = newline + 1

    def _end_line(self) -> None:
        head = bytes(self._prefix).strip()
        self._prefix.clear()
        if self._first is not None:
            self.first_line = bytes(self._first)
            self._first = None
        if not head:
            self.blank_lines += 1
        elif head.startswith(b'{"error"'):
            self.error_lines.append(head[:400])
        elif head.startswith(b"{"):
            self.motion_lines += 1
        else:
            self.other_lines += 1


class ResponseParser:
    """Feed it the bytes of one HTTP/1.1 response as they arrive. The body
    (chunked, Content-Length, or until EOF) goes to the sink chosen by
    sink_for(status, headers) once the head is read. `state` ends "done"
    for a complete response or "error" (see `error`) for a malformed one."""

    MAX_HEAD = 64 * 1024
    MAX_LINE = 4096

    def __init__(self, sink_for: Callable[[int, dict], Any] | None = None):
        self._sink_for = sink_for or (lambda status, headers: BytesSink())
        self.state = "head"
        self.status: int | None = None
        self.headers: dict[str, str] = {}
        self.framing: str | None = None   # chunked / length / eof / none
        self.sink: Any = None
        self.error: str | None = None
        self.received = 0
        self.extra = 0                     # bytes after the response
        self._head = bytearray()
        self._line = bytearray()
        self._remaining = 0

    @property
    def done(self) -> bool:
        return self.state == "done"

    def _fail(self, message: str) -> None:
        self.state = "error"
        self.error = message

    def feed(self, data: bytes) -> None:
        self.received += len(data)
        i, n = 0, len(data)
        while i < n:
            state = self.state
            if state in ("done", "error"):
                self.extra += n - i
                return
            if state == "head":
                before = len(self._head)
                self._head += data[i:]
                end = self._head.find(b"\r\n\r\n", max(0, before - 3))
                if end < 0:
                    if len(self._head) > self.MAX_HEAD:
                        self._fail("response head larger than 64 KiB")
                    return
                i += end + 4 - before
                head = bytes(self._head[:end])
                self._head.clear()
                self._parse_head(head)
            elif state in ("length", "eof", "chunk_data"):
                take = n - i if state == "eof" else min(self._remaining, n - i)
                self.sink.write(data, i, i + take)
                i += take
                if state != "eof":
                    self._remaining -= take
                    if self._remaining == 0:
                        self.state = "done" if state == "length" else "chunk_crlf"
            else:   # a line: chunk size, the CRLF after a chunk, trailers
                newline = data.find(b"\n", i)
                if newline < 0:
                    self._line += data[i:]
                    if len(self._line) > self.MAX_LINE:
                        self._fail(f"{state} line too long")
                    return
                self._line += data[i:newline]
                i = newline + 1
                line = bytes(self._line).rstrip(b"\r")
                self._line.clear()
                self._parse_line(line)

    def _parse_head(self, head: bytes) -> None:
        lines = head.split(b"\r\n")
        match = re.match(rb"HTTP/1\.[01] (\d{3})", lines[0])
        if not match:
            self._fail(f"bad status line {lines[0][:80]!r}")
            return
        status = int(match.group(1))
        headers: dict[str, str] = {}
        for line in lines[1:]:
            name, sep, value = line.partition(b":")
            if not sep:
                self._fail(f"bad header line {line[:80]!r}")
                return
            key = name.strip().decode("latin-1").lower()
            value_text = value.strip().decode("latin-1")
            headers[key] = (headers[key] + ", " + value_text
                            if key in headers else value_text)
        if 100 <= status < 200:   # 100 Continue and the like: the next head
            self.state = "head"
            return
        self.status, self.headers = status, headers
        self.sink = self._sink_for(status, headers)
        if "chunked" in headers.get("transfer-encoding", "").lower():
            self.framing, self.state = "chunked", "chunk_size"
        elif "content-length" in headers:
            try:
                self._remaining = int(headers["content-length"])
            except ValueError:
                self._fail("bad Content-Length")
                return
            self.framing = "length"
            self.state = "length" if self._remaining > 0 else "done"
        elif status in (204, 304):
            self.framing, self.state = "none", "done"
        else:
            self.framing, self.state = "eof", "eof"

    def _parse_line(self, line: bytes) -> None:
        if self.state == "chunk_size":
            try:
                size = int(line.split(b";", 1)[0].strip(), 16)
            except ValueError:
                self._fail(f"bad chunk size line {line[:40]!r}")
                return
            if size == 0:
                self.state = "trailers"
            else:
                self._remaining, self.state = size, "chunk_data"
        elif self.state == "chunk_crlf":
            if line:
                self._fail("chunk not followed by CRLF")
            else:
                self.state = "chunk_size"
        elif self.state == "trailers":
            if not line:
                self.state = "done"

    def eof(self) -> None:
        """The peer closed: the end of an until-EOF body, else a cut one."""
        if self.state == "eof":
            self.state = "done"


def read_response(sock: socket.socket, deadline: float,
                  parser: ResponseParser | None = None,
                  stop_when: Callable[[ResponseParser], bool] | None = None
                  ) -> tuple[ResponseParser, str]:
    """Reads a response from a blocking socket until it is complete, the
    peer closes or resets, stop_when(parser) holds, or the deadline passes.
    Returns the parser and how it ended: done / eof (closed before the end)
    / reset / timeout / stopped / protocol / another errno name."""
    parser = parser or ResponseParser()
    while True:
        remaining = deadline - now()
        if remaining <= 0:
            return parser, "timeout"
        sock.settimeout(remaining)
        try:
            data = sock.recv(1 << 20)
        except socket.timeout:
            return parser, "timeout"
        except ConnectionResetError:
            return parser, "reset"
        except OSError as e:
            return parser, errno_name(e)
        if not data:
            parser.eof()
            return parser, "done" if parser.done else "eof"
        parser.feed(data)
        if parser.state == "error":
            return parser, "protocol"
        if parser.done:
            return parser, "done"
        if stop_when is not None and stop_when(parser):
            return parser, "stopped"


# --------------------------------------------------------------------------
# The server under test


class ServerUnderTest:
    """A mugl-server subprocess on 127.0.0.1, port 0 everywhere; the HTTP
    port comes from its event=server_started log line (stderr)."""

    def __init__(self, binary: str, checkpoint: str, log_path: str,
                 extra_args: list[str]):
        self.log_path = log_path
        self._log = open(log_path, "wb")
        self.args = [binary, f"--checkpoint={checkpoint}",
                     "--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
                     "--metrics_host=127.0.0.1", "--metrics_port=0",
                     "--http_address=127.0.0.1:0", "--drain_timeout_s=5",
                     "--drain_linger_ms=0", *extra_args]
        self.process = subprocess.Popen(self.args, stdout=subprocess.DEVNULL,
                                        stderr=self._log,
                                        stdin=subprocess.DEVNULL)
        self.pid = self.process.pid
        self.http_port = 0
        self.exit_code: int | None = None
        self.stop_s: float | None = None

    def log(self) -> str:
        with open(self.log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def log_tail(self, lines: int = 30) -> str:
        return "\n".join(self.log().splitlines()[-lines:])

    def wait_until_ready(self) -> None:
        """The HTTP port from the log, then GET /readyz 200 (bounded)."""
        deadline = now() + STARTUP_TIMEOUT_S
        while not self.http_port:
            if self.process.poll() is not None:
                raise RuntimeError(f"mugl-server exited with "
                                   f"{self.process.returncode}")
            match = re.search(r"event=server_started\b.*?\bhttp_port=(\d+)",
                              self.log())
            if match:
                self.http_port = int(match.group(1))
            elif now() > deadline:
                raise RuntimeError(f"no event=server_started http_port=N in "
                                   f"{STARTUP_TIMEOUT_S:.0f} s")
            else:
                time.sleep(0.05)
        while True:
            status, _ = self.get("/readyz", timeout=2.0)
            if status == 200:
                return
            if self.process.poll() is not None:
                raise RuntimeError(f"mugl-server exited with "
                                   f"{self.process.returncode}")
            if now() > deadline:
                raise RuntimeError(f"GET /readyz not 200 within "
                                   f"{STARTUP_TIMEOUT_S:.0f} s (last: {status})")
            time.sleep(0.1)

    def get(self, path: str, timeout: float) -> tuple[int | None, bytes]:
        """(status, body) of a GET; (None, b"") if it failed."""
        conn = http.client.HTTPConnection(HOST, self.http_port,
                                          timeout=timeout)
        try:
            conn.request("GET", path)
            response = conn.getresponse()
            return response.status, response.read()
        except (OSError, http.client.HTTPException):
            return None, b""
        finally:
            conn.close()

    def alive(self) -> bool:
        return self.process.poll() is None

    def rss_bytes(self) -> int | None:
        try:
            with open(f"/proc/{self.pid}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        return int(line.split()[1]) * 1024
        except OSError:
            pass
        return None

    def open_fds(self) -> int | None:
        try:
            return len(os.listdir(f"/proc/{self.pid}/fd"))
        except OSError:
            return None

    def nofile_limit(self) -> int | None:
        """The server's own RLIMIT_NOFILE soft limit (/proc/PID/limits)."""
        try:
            with open(f"/proc/{self.pid}/limits") as f:
                for line in f:
                    if line.startswith("Max open files"):
                        soft = line.split()[3]
                        return None if soft == "unlimited" else int(soft)
        except (OSError, IndexError, ValueError):
            pass
        return None

    def stop(self) -> None:
        """SIGTERM to the PID started, SIGKILL after STOP_TIMEOUT_S."""
        if self.process.poll() is None:
            start = now()
            os.kill(self.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.kill(self.pid, signal.SIGKILL)
                self.process.wait(timeout=STOP_TIMEOUT_S)
            self.stop_s = now() - start
        self.exit_code = self.process.returncode
        self._log.close()


class RssSampler(threading.Thread):
    """The server's VmRSS every 100 ms: the maximum overall and per phase
    (the scenario running when it was sampled)."""

    def __init__(self, server: ServerUnderTest):
        super().__init__(name="rss-sampler", daemon=True)
        self.server = server
        self.phase = "idle"
        self.max_bytes = 0
        self.max_by_phase: dict[str, int] = {}
        self.samples = 0
        self._halt = threading.Event()

    def run(self) -> None:
        while not self._halt.is_set():
            rss = self.server.rss_bytes()
            if rss is None:
                return   # the server is gone
            self.samples += 1
            self.max_bytes = max(self.max_bytes, rss)
            phase = self.phase
            self.max_by_phase[phase] = max(self.max_by_phase.get(phase, 0), rss)
            self._halt.wait(0.1)

    def stop(self) -> None:
        self._halt.set()
        self.join(timeout=2.0)


# --------------------------------------------------------------------------
# Normal requests (http.client, a fresh connection each)


def normal_request(port: int, body: bytes, people: int,
                   timeout: float) -> dict[str, Any]:
    """One POST /v1/motions:generate of 2 motions: status, latency (connect
    to the last byte of the body) and whether both motions are valid."""
    result: dict[str, Any] = {"status": None, "ok": False, "error": None}
    start = time.perf_counter()
    conn = http.client.HTTPConnection(HOST, port, timeout=timeout)
    try:
        conn.request("POST", GENERATE_PATH, body=body,
                     headers={"Content-Type": "application/json"})
        response = conn.getresponse()
        result["status"] = response.status
        data = response.read()
        result["latency_ms"] = (time.perf_counter() - start) * 1000.0
        if response.status != 200:
            result["error"] = f"HTTP {response.status}: {data[:200]!r}"
            return result
        lines = [line for line in data.split(b"\n") if line.strip()]
        if len(lines) != 2:
            result["error"] = f"{len(lines)} lines, expected 2"
            return result
        for line in lines:
            problem = validate_motion(json.loads(line), people, False)
            if problem:
                result["error"] = problem
                return result
        result["ok"] = True
    except socket.timeout:
        result["error"] = "timeout"
    except (OSError, http.client.HTTPException, ValueError) as e:
        result["error"] = f"{type(e).__name__}: {e}"[:200]
    finally:
        conn.close()
        result.setdefault("latency_ms", (time.perf_counter() - start) * 1000.0)
    return result


# --------------------------------------------------------------------------
# Scenario A's held connections, in a process of their own (selectors, no
# threads), so that keeping 6,000 sockets busy does not take the GIL from
# the latency measurement in the main process.


class _Held:
    __slots__ = ("kind", "sock", "connecting", "opened", "lines", "seq")

    def __init__(self, kind: str, sock: socket.socket, seq: int):
        self.kind, self.sock, self.seq = kind, sock, seq
        self.connecting = True
        self.opened = now()
        self.lines = 0


def hold_connections(port: int, n_idle: int, n_trickle: int,
                     reopen_budget: int, max_seconds: float, stop_event,
                     report) -> None:
    """Holds n_idle idle and n_trickle trickling connections to port until
    stop_event is set (or max_seconds pass), re-opening those the server
    closes while reopen_budget lasts. Sends a stats dict through `report`
    every 250 ms and a last one (final=True) after closing everything."""
    start = now()
    hard_stop = start + max_seconds
    selector = selectors.DefaultSelector()
    held: dict[int, _Held] = {}              # id -> connection
    pending: collections.deque = collections.deque()   # (not_before, kind)
    trickle_due: list = []                   # heap of (when, seq, id)
    request_line = f"POST {GENERATE_PATH} HTTP/1.1\r\n".encode()
    stats: dict[str, Any] = {
        "target_idle": n_idle, "target_trickle": n_trickle,
        "open_idle": 0, "open_trickle": 0, "connecting": 0,
        "connects_started": 0, "established": 0, "reopens": 0,
        "reopens_refused": 0, "closed_by_server": {"idle": 0, "trickle": 0},
        "resets": {"idle": 0, "trickle": 0}, "connect_errors": {},
        "responses": {}, "trickle_lines_sent": 0, "emfile": 0,
        "all_open_after_s": None, "final": False,
        "lifetime_s": {"idle": [], "trickle": []},
    }
    lifetimes: dict[str, list[float]] = {"idle": [], "trickle": []}
    seq = 0
    total = n_idle + n_trickle
    for i in range(total):   # the tricklers spread evenly among the idle
        trickles = (i + 1) * n_trickle // total > i * n_trickle // total
        pending.append((0.0, "trickle" if trickles else "idle"))

    def opened_count(kind: str) -> str:
        return "open_idle" if kind == "idle" else "open_trickle"

    def close(conn: _Held, why: str | None) -> None:
        """Closes conn; unless we are stopping, queues a replacement."""
        try:
            selector.unregister(conn.sock)
        except (KeyError, ValueError):
            pass
        conn.sock.close()
        held.pop(id(conn), None)
        if conn.connecting:
            stats["connecting"] -= 1
        else:
            stats[opened_count(conn.kind)] -= 1
        if why is None:
            return
        if why in ("closed", "answered", "reset"):   # the server ended it
            lifetimes[conn.kind].append(now() - conn.opened)
        replace(conn.kind)

    def replace(kind: str) -> None:
        """Queues a new connection of `kind` while the budget lasts."""
        if stats["reopens"] < reopen_budget:
            stats["reopens"] += 1
            pending.append((now() + A_REOPEN_DELAY_S, kind))
        else:
            stats["reopens_refused"] += 1

    def count(table: str, key: str) -> None:
        stats[table][key] = stats[table].get(key, 0) + 1

    last_report = last_scan = 0.0
    while not stop_event.is_set() and now() < hard_stop:
        t = now()
        # Open what is due, at most 256 a turn (the kernel's SYN queue).
        for _ in range(256):
            if not pending or pending[0][0] > t:
                break
            _, kind = pending.popleft()
            try:
                sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            except OSError as e:
                stats["emfile"] += 1
                pending.appendleft((t + 0.5, kind))
                if e.errno not in (errno.EMFILE, errno.ENFILE):
                    raise
                break
            sock.setblocking(False)
            seq += 1
            conn = _Held(kind, sock, seq)
            stats["connects_started"] += 1
            code = sock.connect_ex((HOST, port))
            if code not in (0, errno.EINPROGRESS):
                sock.close()
                count("connect_errors", errno.errorcode.get(code, str(code)))
                replace(kind)
                continue
            held[id(conn)] = conn
            stats["connecting"] += 1
            selector.register(sock, selectors.EVENT_WRITE, conn)
        # Socket events.
        for key, _mask in selector.select(timeout=0.02):
            conn = key.data
            if conn.connecting:
                code = conn.sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
                if code:
                    count("connect_errors", errno.errorcode.get(code, str(code)))
                    close(conn, "connect_error")
                    continue
                conn.connecting = False
                conn.opened = now()
                stats["connecting"] -= 1
                stats[opened_count(conn.kind)] += 1
                stats["established"] += 1
                selector.modify(conn.sock, selectors.EVENT_READ, conn)
                if conn.kind == "trickle":
                    try:
                        conn.sock.send(request_line)
                    except OSError:
                        count("resets", "trickle")
                        close(conn, "reset")
                        continue
                    heapq.heappush(trickle_due, (now() + 1.0, conn.seq,
                                                 id(conn)))
                continue
            try:
                data = conn.sock.recv(4096)
            except (ConnectionResetError, BrokenPipeError):
                count("resets", conn.kind)
                close(conn, "reset")
                continue
            except BlockingIOError:
                continue
            except OSError as e:
                count("connect_errors", errno_name(e))
                close(conn, "error")
                continue
            if not data:
                count("closed_by_server", conn.kind)
                close(conn, "closed")
                continue
            # The server answered (408, 503, 400...): note the status, drop
            # the connection and open another.
            match = re.match(rb"HTTP/1\.[01] (\d{3})", data)
            count("responses", (match.group(1).decode() if match else "?")
                  + " " + conn.kind)
            close(conn, "answered")
        # Trickle: one more header line a second on each trickler.
        t = now()
        while trickle_due and trickle_due[0][0] <= t:
            _, conn_seq, conn_id = heapq.heappop(trickle_due)
            conn = held.get(conn_id)
            if conn is None or conn.seq != conn_seq:
                continue   # closed since
            conn.lines += 1
            try:
                conn.sock.send(f"X-Slow-{conn.lines}: x\r\n".encode())
                stats["trickle_lines_sent"] += 1
            except BlockingIOError:
                pass
            except OSError:
                count("resets", "trickle")
                close(conn, "reset")
                continue
            heapq.heappush(trickle_due, (t + 1.0, conn_seq, conn_id))
        # Connections still connecting after A_CONNECT_TIMEOUT_S: retry
        # (looked for once a second).
        if stats["connecting"] and t - last_scan >= 1.0:
            last_scan = t
            for conn in [c for c in held.values() if c.connecting and
                         t - c.opened > A_CONNECT_TIMEOUT_S]:
                count("connect_errors", "connect_timeout")
                close(conn, "connect_timeout")
        if (stats["all_open_after_s"] is None
                and stats["open_idle"] >= n_idle
                and stats["open_trickle"] >= n_trickle):
            stats["all_open_after_s"] = now() - start
        if t - last_report >= 0.25:
            last_report = t
            report.send(stats)
    for conn in list(held.values()):
        close(conn, None)
    selector.close()
    stats["lifetime_s"] = {kind: [round(x, 2) for x in values]
                           for kind, values in lifetimes.items()}
    stats["final"] = True
    report.send(stats)
    report.close()


def stream_sink_for(status: int, headers: dict) -> Any:
    """The sink of a generate response: lines counted for a 200 stream, the
    bytes kept for an error."""
    return NdjsonSink() if status == 200 else BytesSink()


@dataclass
class _BurstConn:
    """One of scenario B's connections (a non-blocking socket)."""
    index: int
    sock: socket.socket
    request: bytes
    sent: int = 0
    connecting: bool = True
    parser: ResponseParser = field(
        default_factory=lambda: ResponseParser(stream_sink_for))
    outcome: str = ""
    detail: str = ""
    done_s: float | None = None


# --------------------------------------------------------------------------
# The probe


@dataclass
class Check:
    name: str
    passed: bool
    detail: str


@dataclass
class Probe:
    args: argparse.Namespace
    sizes: Sizes
    server: ServerUnderTest
    class_name: str = ""
    people: int = 2
    checks: list[Check] = field(default_factory=list)
    figures: dict[str, Any] = field(default_factory=dict)
    probe_fd_budget: int = 0
    server_fd_budget: int = 0

    @property
    def port(self) -> int:
        return self.server.http_port

    def check(self, name: str, passed: bool, detail: str) -> None:
        self.checks.append(Check(name, passed, detail))
        print(f"[{'PASS' if passed else 'FAIL'}] {name}: {detail}",
              flush=True)

    def note(self, text: str) -> None:
        print(f"       {text}", flush=True)

    # -- setup ------------------------------------------------------------

    def pick_class(self) -> None:
        """A two-person class from GET /v1/actions: "hugging" if it is one."""
        status, body = self.server.get("/v1/actions", timeout=10.0)
        if status != 200:
            raise RuntimeError(f"GET /v1/actions answered {status}")
        actions = json.loads(body).get("actions", [])
        two = [a for a in actions if int(a.get("numPeople", 0)) == 2]
        if not two:
            raise RuntimeError("no two-person class in GET /v1/actions")
        chosen = next((a for a in two if a.get("name") == "hugging"), two[0])
        self.class_name = chosen["name"]
        self.people = 2
        self.figures["class"] = {"name": self.class_name, "id": chosen.get("id"),
                                 "numPeople": 2}

    def size_fd_budgets(self, probe_soft: int) -> None:
        probe_open = len(os.listdir("/proc/self/fd"))
        self.probe_fd_budget = probe_soft - probe_open - PROBE_FD_MARGIN
        server_soft = self.server.nofile_limit() or probe_soft
        server_open = self.server.open_fds() or 0
        self.server_fd_budget = server_soft - server_open - SERVER_FD_MARGIN
        self.figures["fd_limits"] = {
            "probe_soft": probe_soft, "probe_open": probe_open,
            "server_soft": server_soft, "server_open_idle": server_open,
            "probe_budget": self.probe_fd_budget,
            "server_budget": self.server_fd_budget}

    def fit(self, wanted: int) -> int:
        """How many connections of `wanted` both processes' limits allow."""
        return max(0, min(wanted, self.probe_fd_budget, self.server_fd_budget))

    def settle(self, label: str) -> None:
        """Between scenarios: wait (bounded) until /readyz answers 200."""
        deadline = now() + 30.0
        start = now()
        while now() < deadline and self.server.alive():
            status, _ = self.server.get("/readyz", timeout=2.0)
            if status == 200:
                if now() - start > 1.0:
                    self.note(f"(server ready again {now() - start:.1f} s "
                              f"after {label})")
                return
            time.sleep(0.2)
        self.note(f"(server not ready within 30 s after {label})")

    # -- scenario A -------------------------------------------------------

    def scenario_a(self) -> None:
        sizes = self.sizes
        total = sizes.idle + sizes.trickle
        fits = self.fit(total + 16) - 16
        n_idle, n_trickle = sizes.idle, sizes.trickle
        if fits < total:
            scale = max(0, fits) / total
            n_idle, n_trickle = int(sizes.idle * scale), int(sizes.trickle * scale)
            self.note(f"(A scaled to {n_idle} idle + {n_trickle} trickling "
                      f"connections: file-descriptor limits)")
        print(f"-- A: starvation: {n_idle} idle + {n_trickle} trickling "
              f"connections, {sizes.sequential} sequential requests over "
              f"{sizes.window_s:.0f} s", flush=True)
        figures: dict[str, Any] = {"idle": n_idle, "trickle": n_trickle,
                                   "sequential": sizes.sequential}
        self.figures["scenario_a"] = figures
        hard_deadline = (now() + A_SETTLE_S + A_RAMP_S + sizes.window_s
                         + A_EXTRA_S)
        context = multiprocessing.get_context("spawn")
        stop_event = context.Event()
        receiver, sender = context.Pipe(duplex=False)
        worker = context.Process(
            target=hold_connections, name="held-connections", daemon=True,
            args=(self.port, n_idle, n_trickle,
                  A_REOPEN_FACTOR * (n_idle + n_trickle),
                  A_SETTLE_S + A_RAMP_S + sizes.window_s + A_EXTRA_S + 10.0,
                  stop_event, sender))
        worker.start()
        sender.close()
        stats: dict[str, Any] = {}

        def latest_stats(wait: float = 0.0) -> dict[str, Any]:
            nonlocal stats
            try:
                while receiver.poll(wait):
                    stats = receiver.recv()
                    wait = 0.0
                    if stats.get("final"):
                        break
            except (EOFError, OSError):
                pass
            return stats

        # Wait (bounded) for both populations to be open.
        settle_deadline = now() + A_SETTLE_S
        while now() < settle_deadline and worker.is_alive():
            if latest_stats(0.25).get("all_open_after_s") is not None:
                break
        stats = latest_stats()
        figures["all_open_after_s"] = rounded(stats.get("all_open_after_s"))
        self.note(f"held connections: {stats.get('open_idle', 0)} idle + "
                  f"{stats.get('open_trickle', 0)} trickling open "
                  + (f"after {stats['all_open_after_s']:.1f} s"
                     if stats.get("all_open_after_s") is not None else
                     f"(not all open after {A_SETTLE_S:.0f} s; "
                     f"{stats.get('connecting', 0)} still connecting)"))

        # The connects are done once the kernel has queued them: give the
        # server a moment to accept the initial burst before measuring (the
        # populations keep being held, and re-opened, throughout).
        time.sleep(A_RAMP_S)

        # The sequential requests, paced across the window.
        body = generate_body(self.class_name, 2, 7)
        results: list[dict[str, Any]] = []
        min_open = [n_idle, n_trickle]
        interval = sizes.window_s / max(1, sizes.sequential)
        start = now()
        consecutive_timeouts = 0
        gave_up = None
        for i in range(sizes.sequential):
            if not self.server.alive():
                gave_up = "the server exited"
                break
            if now() >= hard_deadline:
                gave_up = "scenario deadline"
                break
            if consecutive_timeouts >= A_GIVE_UP_AFTER_TIMEOUTS:
                gave_up = f"{consecutive_timeouts} consecutive timeouts"
                break
            delay = start + i * interval - now()
            if delay > 0:
                time.sleep(delay)
            current = latest_stats()
            min_open[0] = min(min_open[0], current.get("open_idle", 0))
            min_open[1] = min(min_open[1], current.get("open_trickle", 0))
            timeout = max(1.0, min(A_REQUEST_TIMEOUT_S, hard_deadline - now()))
            result = normal_request(self.port, body, self.people, timeout)
            results.append(result)
            consecutive_timeouts = (consecutive_timeouts + 1
                                    if result["error"] == "timeout" else 0)
        request_phase_s = now() - start

        # Stop the held connections and collect their last figures.
        stop_event.set()
        final_deadline = now() + 15.0
        while now() < final_deadline and not stats.get("final"):
            latest_stats(0.5)
            if not worker.is_alive() and not receiver.poll():
                break
        worker.join(timeout=5.0)
        if worker.is_alive():
            worker.kill()
            worker.join(timeout=5.0)

        ok = [r for r in results if r["ok"]]
        # Every attempted request's time to its answer (or to its failure:
        # a timeout counts as the time waited).
        latencies = [r["latency_ms"] for r in results]
        errors = collections.Counter(r["error"].split(":")[0]
                                     for r in results if not r["ok"])
        lifetimes = stats.get("lifetime_s", {})
        figures.update({
            "attempted": len(results), "ok": len(ok),
            "not_attempted": sizes.sequential - len(results),
            "gave_up": gave_up, "errors": dict(errors),
            "request_phase_s": round(request_phase_s, 2),
            "latency_ms": {"p50": rounded(percentile(latencies, 50), 2),
                           "p90": rounded(percentile(latencies, 90), 2),
                           "p99": rounded(percentile(latencies, 99), 2),
                           "max": rounded(max(latencies, default=None), 2)},
            "latencies_ms": [round(r["latency_ms"], 2) for r in results],
            "min_open_during_requests": {"idle": min_open[0],
                                         "trickle": min_open[1]},
            "held": {k: v for k, v in stats.items() if k != "lifetime_s"},
            "server_ended_after_s": {
                kind: {"n": len(values),
                       "min": min(values) if values else None,
                       "median": statistics.median(values) if values else None,
                       "max": max(values) if values else None}
                for kind, values in lifetimes.items()},
        })
        self.note(f"held connections during the requests: at least "
                  f"{min_open[0]} idle + {min_open[1]} trickling open; "
                  f"closed by the server: {stats.get('closed_by_server')}, "
                  f"resets: {stats.get('resets')}, answers: "
                  f"{stats.get('responses') or '{}'}, re-opened "
                  f"{stats.get('reopens', 0)}, connect errors: "
                  f"{stats.get('connect_errors') or '{}'}")
        for kind, f in figures["server_ended_after_s"].items():
            if f["n"]:
                self.note(f"the server ended {f['n']} {kind} connections "
                          f"(closed, answered or reset) after "
                          f"{f['min']:.1f}/{f['median']:.1f}/{f['max']:.1f} s "
                          f"(min/median/max)")
        detail = (f"{len(ok)}/{sizes.sequential} answered 200 with 2 motions"
                  f" ({len(results)} attempted"
                  + (f", stopped: {gave_up}" if gave_up else "")
                  + (f"; failures: {dict(errors)}" if errors else "") + ")")
        self.check("A: sequential requests beside idle and trickling "
                   "connections", len(ok) == sizes.sequential, detail)
        lat = figures["latency_ms"]
        p99 = lat["p99"]
        self.check(f"A: latency p99 < {A_P99_LIMIT_MS:.0f} ms",
                   p99 is not None and p99 < A_P99_LIMIT_MS
                   and len(ok) == sizes.sequential,
                   f"p50 {fmt_ms(lat['p50'])} p90 {fmt_ms(lat['p90'])} "
                   f"p99 {fmt_ms(p99)} max {fmt_ms(lat['max'])} ms over "
                   f"{len(latencies)} requests"
                   + ("" if len(ok) == sizes.sequential else
                      f" ({len(ok)} of {sizes.sequential} succeeded)"))

    # -- scenario B -------------------------------------------------------

    def scenario_b(self) -> None:
        sizes = self.sizes
        n = self.fit(sizes.burst)
        if n < sizes.burst:
            self.note(f"(B scaled to {n} connections: file-descriptor limits)")
        print(f"-- B: burst: {n} connections at once, each count="
              f"{sizes.burst_count} upsampled \"{self.class_name}\"",
              flush=True)
        count_wanted = sizes.burst_count
        selector = selectors.DefaultSelector()
        conns: list[_BurstConn] = []
        start = now()
        deadline = start + sizes.burst_deadline_s
        outcomes: collections.Counter = collections.Counter()
        details: collections.Counter = collections.Counter()
        live = 0
        for i in range(n):
            sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            sock.setblocking(False)
            body = generate_body(self.class_name, count_wanted, 1000 + i,
                                 upsample=True)
            conn = _BurstConn(i, sock, raw_request(self.port, body))
            conns.append(conn)
            code = sock.connect_ex((HOST, self.port))
            if code not in (0, errno.EINPROGRESS):
                conn.outcome = "connect_error"
                conn.detail = errno.errorcode.get(code, str(code))
                sock.close()
                continue
            selector.register(sock, selectors.EVENT_WRITE, conn)
            live += 1

        def finish(conn: _BurstConn, outcome: str, detail: str = "") -> None:
            nonlocal live
            conn.outcome, conn.detail = outcome, detail
            conn.done_s = now() - start
            try:
                selector.unregister(conn.sock)
            except (KeyError, ValueError):
                pass
            conn.sock.close()
            live -= 1

        def classify(conn: _BurstConn) -> None:
            """A complete response: which outcome it is."""
            p = conn.parser
            if p.status == 200:
                sink: NdjsonSink = p.sink
                problem = None
                if p.framing != "chunked":
                    problem = f"framing {p.framing}, not chunked"
                elif sink.error_lines:
                    problem = "error line " + sink.error_lines[0][:120].decode(
                        "utf-8", "replace")
                elif sink.motion_lines != count_wanted or sink.other_lines:
                    problem = (f"{sink.motion_lines} motion lines, "
                               f"{sink.other_lines} others")
                elif sink.unterminated:
                    problem = "last line not terminated"
                else:
                    try:
                        problem = validate_motion(json.loads(sink.first_line),
                                                  self.people, True)
                    except ValueError:
                        problem = "first motion is not JSON"
                if problem:
                    finish(conn, "other", "200 " + problem)
                else:
                    finish(conn, "complete")
            elif p.status in (429, 503):
                error = parse_error_body(bytes(p.sink.data))
                if error is None:
                    finish(conn, "other", f"{p.status} without a JSON error "
                           f"object: {bytes(p.sink.data[:80])!r}")
                else:
                    finish(conn, str(p.status), error["code"])
            else:
                body = bytes(p.sink.data[:120]) if isinstance(
                    p.sink, BytesSink) else b""
                finish(conn, "other", f"HTTP {p.status} {body!r}")

        while live > 0 and now() < deadline:
            for key, mask in selector.select(timeout=0.5):
                conn = key.data
                if conn.connecting:
                    code = conn.sock.getsockopt(socket.SOL_SOCKET,
                                                socket.SO_ERROR)
                    if code:
                        finish(conn, "connect_error",
                               errno.errorcode.get(code, str(code)))
                        continue
                    conn.connecting = False
                    selector.modify(conn.sock,
                                    selectors.EVENT_READ | selectors.EVENT_WRITE,
                                    conn)
                if conn.sent < len(conn.request) and mask & selectors.EVENT_WRITE:
                    try:
                        conn.sent += conn.sock.send(conn.request[conn.sent:])
                    except BlockingIOError:
                        pass
                    except (ConnectionResetError, BrokenPipeError) as e:
                        finish(conn, "reset", "send " + errno_name(e))
                        continue
                    if conn.sent == len(conn.request):
                        selector.modify(conn.sock, selectors.EVENT_READ, conn)
                if not mask & selectors.EVENT_READ:
                    continue
                try:
                    data = conn.sock.recv(1 << 20)
                except BlockingIOError:
                    continue
                except ConnectionResetError as e:
                    finish(conn, "reset", errno_name(e))
                    continue
                except OSError as e:
                    finish(conn, "reset", errno_name(e))
                    continue
                if not data:
                    conn.parser.eof()
                    if conn.parser.done:
                        classify(conn)
                    else:
                        finish(conn, "eof", f"after {conn.parser.received} "
                               f"bytes (state {conn.parser.state})")
                    continue
                conn.parser.feed(data)
                if conn.parser.state == "error":
                    finish(conn, "other", "protocol: " + str(conn.parser.error))
                elif conn.parser.done:
                    classify(conn)
        for conn in conns:
            if not conn.outcome:
                finish(conn, "timeout", f"{conn.parser.received} bytes, "
                       f"state {conn.parser.state}")
        selector.close()
        elapsed = now() - start
        for conn in conns:
            outcomes[conn.outcome] += 1
            if conn.outcome not in ("complete", "429", "503"):
                details[f"{conn.outcome}: {conn.detail}"[:160]] += 1
        refusal_s = [c.done_s for c in conns if c.outcome in ("429", "503")]
        complete_s = [c.done_s for c in conns if c.outcome == "complete"]
        total_bytes = sum(c.parser.received for c in conns)
        resets = outcomes["reset"] + outcomes["eof"] + outcomes["connect_error"]
        others = outcomes["other"] + outcomes["timeout"]
        self.figures["scenario_b"] = {
            "connections": n, "elapsed_s": round(elapsed, 2),
            "outcomes": dict(outcomes), "failure_details": dict(details),
            "bytes_received": total_bytes,
            "refused_after_s": {"median": rounded(percentile(refusal_s, 50)),
                                "max": rounded(max(refusal_s, default=None))},
            "complete_after_s": {"min": rounded(min(complete_s, default=None)),
                                 "max": rounded(max(complete_s, default=None))},
        }
        self.note(f"{n} connections in {elapsed:.1f} s, "
                  f"{total_bytes / 1e6:.0f} MB read: complete "
                  f"{outcomes['complete']}, 429 {outcomes['429']}, 503 "
                  f"{outcomes['503']}, resets {outcomes['reset']}, "
                  f"unexpected EOF {outcomes['eof']}, connect errors "
                  f"{outcomes['connect_error']}, other {outcomes['other']}, "
                  f"unfinished {outcomes['timeout']}")
        if refusal_s:
            self.note(f"429/503 answered after {percentile(refusal_s, 50):.2f}"
                      f" s median, {max(refusal_s):.2f} s max")
        for text, times in details.most_common(5):
            self.note(f"{times} x {text}")
        self.check("B: no resets or connection errors", resets == 0,
                   f"resets {outcomes['reset']}, unexpected EOF "
                   f"{outcomes['eof']}, connect errors "
                   f"{outcomes['connect_error']}")
        self.check("B: every connection a complete stream or 429/503 + JSON "
                   "error", others == 0,
                   f"complete {outcomes['complete']} + 429 {outcomes['429']}"
                   f" + 503 {outcomes['503']} of {n}; other "
                   f"{outcomes['other']}, unfinished at "
                   f"{sizes.burst_deadline_s:.0f} s {outcomes['timeout']}")
        self.check("B: at least one complete stream", outcomes["complete"] > 0,
                   f"{outcomes['complete']} complete "
                   f"{count_wanted}-motion streams")

    # -- scenario C -------------------------------------------------------

    def connect(self, timeout: float = 5.0,
                rcvbuf: int | None = None) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        sock.settimeout(timeout)
        sock.connect((HOST, self.port))
        return sock

    def c_big_body(self) -> None:
        """Content-Length 10 MiB: 413 before the body is sent."""
        length = 10 * 1024 * 1024
        start = now()
        sock = self.connect()
        try:
            sock.sendall((f"POST {GENERATE_PATH} HTTP/1.1\r\nHost: {HOST}\r\n"
                          "Content-Type: application/json\r\n"
                          f"Content-Length: {length}\r\n\r\n").encode()
                         + b"{" + b" " * 1023)   # 1 KiB of 10 MiB sent
            parser, how = read_response(sock, now() + C_413_WITHIN_S)
        finally:
            sock.close()
        elapsed = now() - start
        json_body = (parser.sink is not None and
                     parse_error_body(bytes(parser.sink.data)) is not None)
        self.figures.setdefault("scenario_c", {})["big_body"] = {
            "status": parser.status, "ended": how, "seconds": round(elapsed, 3),
            "json_error_body": json_body}
        self.check(f"C: 10 MiB Content-Length refused 413 within "
                   f"{C_413_WITHIN_S:.0f} s, 1 KiB of the body sent",
                   parser.status == 413 and parser.done,
                   f"status {parser.status} ({how}) after {elapsed:.2f} s"
                   f"{', JSON error body' if json_body else ''}")

    def c_garbage(self) -> None:
        start = now()
        sock = self.connect()
        try:
            sock.sendall(b"\x00\xffGARBAGE\r\n\r\n")
            parser, how = read_response(sock, now() + 5.0)
        finally:
            sock.close()
        elapsed = now() - start
        json_body = (parser.sink is not None and
                     parse_error_body(bytes(parser.sink.data)) is not None)
        self.figures.setdefault("scenario_c", {})["garbage"] = {
            "status": parser.status, "ended": how, "seconds": round(elapsed, 3),
            "json_error_body": json_body}
        self.check("C: garbage bytes answered 400",
                   parser.status == 400,
                   f"status {parser.status} ({how}) after {elapsed:.2f} s"
                   f"{', JSON error body' if json_body else ''}")

    def c_short_body(self, out: dict[str, Any]) -> None:
        """Content-Length 100, 10 bytes sent: 408/400 or a clean close
        within the request timeout. Runs in a thread beside the others."""
        limit = self.args.request_timeout + C_TIMEOUT_SLACK_S
        start = now()
        try:
            sock = self.connect()
        except OSError as e:
            out.update(status=None, ended=errno_name(e), seconds=0.0)
            return
        try:
            sock.sendall((f"POST {GENERATE_PATH} HTTP/1.1\r\nHost: {HOST}\r\n"
                          "Content-Type: application/json\r\n"
                          "Content-Length: 100\r\n\r\n").encode()
                         + b'{"count":1')
            parser, how = read_response(sock, start + limit + 5.0)
            seconds = now() - start
            if how == "done":
                # Answered: whether the server also closes (informational;
                # the connection cannot carry another request).
                _, closed = read_response(sock, now() + 1.0,
                                          parser=ResponseParser())
                how = ("answered, then closed" if closed in ("eof", "done")
                       else f"answered, then not closed in 1 s ({closed})")
        except OSError as e:
            parser, how, seconds = ResponseParser(), errno_name(e), now() - start
        finally:
            sock.close()
        out.update(status=parser.status, ended=how, seconds=round(seconds, 3))

    def c_slow_and_vanishing(self) -> None:
        """A slow reader and a mid-stream disconnect, each asking for 256
        upsampled motions; normal requests meanwhile must take < 1 s."""
        big = generate_body(self.class_name, 256, 99, upsample=True)
        request = raw_request(self.port, big)
        slow: dict[str, Any] = {}
        gone: dict[str, Any] = {}
        def slow_reader() -> None:
            try:
                sock = self.connect(rcvbuf=16 * 1024)
                sock.sendall(request)
                time.sleep(C_SLOW_READER_S)   # reads nothing meanwhile
                sock.close()
                slow["ok"] = True
            except OSError as e:
                slow["error"] = errno_name(e)

        def disconnect() -> None:
            try:
                sock = self.connect()
                sock.sendall(request)
                parser, how = read_response(
                    sock, now() + 10.0,
                    parser=ResponseParser(stream_sink_for),
                    stop_when=lambda p: isinstance(p.sink, NdjsonSink)
                    and p.sink.lines >= 2)
                sock.close()   # mid-stream: the server has more to write
                gone.update(status=parser.status, ended=how,
                            lines=(parser.sink.lines
                                   if isinstance(parser.sink, NdjsonSink)
                                   else 0))
            except OSError as e:
                gone["error"] = errno_name(e)

        threads = [threading.Thread(target=slow_reader, daemon=True),
                   threading.Thread(target=disconnect, daemon=True)]
        start = now()
        for thread in threads:
            thread.start()
        body = generate_body(self.class_name, 2, 7)
        results = []
        for at in (1.0, 2.5, 4.0):   # while the slow reader holds its call
            delay = start + at - now()
            if delay > 0:
                time.sleep(delay)
            results.append(normal_request(self.port, body, self.people, 5.0))
        for thread in threads:
            thread.join(timeout=15.0)
        # One more once both are gone.
        results.append(normal_request(self.port, body, self.people, 5.0))
        latencies = [r["latency_ms"] for r in results]
        ok = all(r["ok"] for r in results)
        worst = max(latencies)
        setup_ok = (gone.get("lines", 0) >= 2 and gone.get("status") == 200
                    and slow.get("ok", False))
        self.figures.setdefault("scenario_c", {})["slow_and_vanishing"] = {
            "slow_reader": slow, "disconnect": gone,
            "normal_latency_ms": [round(x, 2) for x in latencies],
            "normal_errors": [r["error"] for r in results if not r["ok"]]}
        detail = (f"{sum(r['ok'] for r in results)}/{len(results)} normal "
                  f"requests OK, latencies "
                  f"{', '.join(f'{x:.0f}' for x in latencies)} ms; "
                  f"disconnect read {gone.get('lines', 0)} motions "
                  f"(status {gone.get('status')}"
                  f"{', ' + gone['error'] if 'error' in gone else ''}), "
                  f"slow reader {'held' if slow.get('ok') else slow}")
        self.check(f"C: slow reader + mid-stream disconnect, normal "
                   f"requests < {C_NORMAL_LIMIT_S:.0f} s",
                   ok and worst < C_NORMAL_LIMIT_S * 1000.0 and setup_ok,
                   detail)

    def scenario_c(self) -> None:
        print("-- C: bad clients", flush=True)
        short: dict[str, Any] = {}
        short_thread = threading.Thread(target=self.c_short_body,
                                        args=(short,), daemon=True)
        short_thread.start()
        for step in (self.c_big_body, self.c_garbage, self.c_slow_and_vanishing):
            try:
                step()
            except OSError as e:
                self.check(f"C: {step.__name__}", False,
                           f"could not connect or send: {errno_name(e)}")
        short_thread.join(timeout=self.args.request_timeout + 15.0)
        limit = self.args.request_timeout + C_TIMEOUT_SLACK_S
        self.figures.setdefault("scenario_c", {})["short_body"] = short
        ended = str(short.get("ended"))
        answered = short.get("status") in (408, 400)
        clean_close = short.get("status") is None and ended == "eof"
        in_time = short.get("seconds", 1e9) <= limit
        self.check(f"C: body shorter than its Content-Length: 408/400 or a "
                   f"clean close within {limit:.1f} s",
                   (answered or clean_close) and in_time,
                   f"status {short.get('status')} ({ended}) after "
                   f"{short.get('seconds', float('nan')):.2f} s")

    # -- the whole run ----------------------------------------------------

    def run(self, sampler: RssSampler) -> None:
        only = set(self.args.only.upper().split(",")) if self.args.only else {
            "A", "B", "C"}
        for name, scenario in (("A", self.scenario_a), ("B", self.scenario_b),
                               ("C", self.scenario_c)):
            if name not in only:
                continue
            if not self.server.alive():
                self.check(f"{name}: run", False, "the server is not running")
                continue
            sampler.phase = name
            try:
                scenario()
            except Exception as e:   # report it as a failure, run the rest
                self.check(f"{name}: run", False,
                           f"the probe failed: {type(e).__name__}: {e}")
            sampler.phase = f"after {name}"
            self.settle(f"scenario {name}")


def warm_up(port: int, class_name: str, people: int) -> None:
    """A normal request, then one batch of WARM_UP_COUNT upsampled motions
    (--max_batch_size's default), read whole."""
    normal_request(port, generate_body(class_name, 2, 7), people, 30.0)
    conn = http.client.HTTPConnection(HOST, port, timeout=60.0)
    try:
        conn.request("POST", GENERATE_PATH,
                     body=generate_body(class_name, WARM_UP_COUNT, 8,
                                        upsample=True),
                     headers={"Content-Type": "application/json"})
        conn.getresponse().read()
    except (OSError, http.client.HTTPException):
        pass   # the scenarios will say what is wrong
    finally:
        conn.close()


def raise_nofile_limit() -> int:
    """The soft RLIMIT_NOFILE raised to the hard one; the new soft limit."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    target = hard
    if hard == resource.RLIM_INFINITY:
        try:
            with open("/proc/sys/fs/nr_open") as f:
                target = int(f.read())
        except (OSError, ValueError):
            target = 1 << 20
    if target > soft:
        try:
            resource.setrlimit(resource.RLIMIT_NOFILE, (target, hard))
            soft = target
        except (ValueError, OSError):
            pass
    return soft


def find_checkpoint(args: argparse.Namespace, work_dir: str) -> str | None:
    """--checkpoint if it exists, else the release of --import-from imported
    with --importer (as tests/client/python/conftest.py does), else None."""
    if args.checkpoint and os.path.isfile(args.checkpoint):
        return args.checkpoint
    release = args.import_from
    if (release and os.path.isfile(os.path.join(release, "model_199.pt"))
            and args.importer and os.access(args.importer, os.X_OK)):
        out = os.path.join(work_dir, "mugl.mugl")
        print(f"importing {release} with {args.importer}", flush=True)
        subprocess.run([args.importer, "--release", release, "--out", out],
                       check=True, timeout=300, stdout=subprocess.DEVNULL)
        return out
    return None


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", required=True, help="mugl-server binary")
    parser.add_argument("--checkpoint", help="a .mugl checkpoint")
    parser.add_argument("--import-from", help="a published release folder "
                        "(model_199.pt) to import when --checkpoint is absent")
    parser.add_argument("--importer", help="the mugl-import binary")
    parser.add_argument("--quick", action="store_true",
                        help="smaller populations (for ctest)")
    parser.add_argument("--json", help="write the figures here as JSON")
    parser.add_argument("--server-arg", action="append", default=[],
                        help="an extra mugl-server flag (repeatable)")
    parser.add_argument("--request-timeout", type=float, default=10.0,
                        help="the server's whole-request deadline, seconds")
    parser.add_argument("--only", help="scenarios to run, e.g. A,C")
    parser.add_argument("--work-dir", help="keep the server log (and an "
                        "imported checkpoint) here")
    args = parser.parse_args()

    if not os.access(args.server, os.X_OK):
        print(f"SKIPPED: {args.server} is not built")
        return SKIPPED_EXIT_CODE
    work_dir = args.work_dir or tempfile.mkdtemp(prefix="mugl-http-edge-")
    os.makedirs(work_dir, exist_ok=True)
    keep_work_dir = bool(args.work_dir)
    try:
        checkpoint = find_checkpoint(args, work_dir)
    except (subprocess.SubprocessError, OSError) as e:
        print(f"FAIL: importing the published weights failed: {e}")
        return 1
    if checkpoint is None:
        print(f"SKIPPED: no published weights: {args.checkpoint} is absent "
              f"(scripts/fetch-weights makes it) and there is no "
              f"{args.import_from}/model_199.pt with an importer")
        if not keep_work_dir:
            shutil.rmtree(work_dir, ignore_errors=True)
        return SKIPPED_EXIT_CODE

    sizes = QUICK if args.quick else FULL
    nofile = raise_nofile_limit()
    log_path = os.path.join(work_dir, "mugl-server.log")
    print(f"mugl-server HTTP edge probe ({'quick' if args.quick else 'full'}"
          f" sizes): {args.server}, checkpoint {checkpoint}", flush=True)
    server = ServerUnderTest(args.server, checkpoint, log_path, args.server_arg)
    probe = Probe(args, sizes, server)
    probe.figures.update(mode="quick" if args.quick else "full",
                         server_args=server.args[1:],
                         request_timeout_s=args.request_timeout)
    sampler = RssSampler(server)
    started = now()
    try:
        try:
            server.wait_until_ready()
            probe.pick_class()
        except (RuntimeError, ValueError, OSError) as e:
            probe.check("server started and ready", False,
                        f"{e}; log {log_path}:\n{server.log_tail()}")
        else:
            probe.size_fd_budgets(nofile)
            fd = probe.figures["fd_limits"]
            print(f"server pid {server.pid}, http port {server.http_port}, "
                  f"ready after {now() - started:.1f} s; class "
                  f"\"{probe.class_name}\"; RLIMIT_NOFILE probe "
                  f"{fd['probe_soft']}, server {fd['server_soft']} "
                  f"({fd['server_open_idle']} open)", flush=True)
            # Warm up first, so that the model's one-time allocations (its
            # workspace at the largest batch) are not counted as growth
            # under load; then the idle RSS.
            ready_rss = server.rss_bytes() or 0
            warm_up(server.http_port, probe.class_name, probe.people)
            time.sleep(0.5)
            idle_samples = []
            for _ in range(5):
                idle_samples.append(server.rss_bytes() or 0)
                time.sleep(0.1)
            idle = int(statistics.median(idle_samples))
            sampler.start()
            probe.run(sampler)
            sampler.stop()
            status, _ = server.get("/readyz", timeout=5.0)
            probe.check("server alive and ready after the probe",
                        server.alive() and status == 200,
                        f"process {'running' if server.alive() else 'exited'}"
                        f", GET /readyz {status}")
            mib = 1024.0 * 1024.0
            growth = (sampler.max_bytes - idle) / mib
            probe.figures["rss"] = {
                "ready_mib": round(ready_rss / mib, 1),
                "idle_mib": round(idle / mib, 1),
                "max_mib": round(sampler.max_bytes / mib, 1),
                "growth_mib": round(growth, 1), "samples": sampler.samples,
                "max_by_phase_mib": {k: round(v / mib, 1) for k, v in
                                     sampler.max_by_phase.items()}}
            phases = ", ".join(f"{k} {v / mib:.0f}" for k, v in
                               sampler.max_by_phase.items())
            probe.check(f"RSS growth <= {RSS_GROWTH_LIMIT_MIB:.0f} MiB",
                        growth <= RSS_GROWTH_LIMIT_MIB,
                        f"idle {idle / mib:.0f} MiB (after the warm-up; "
                        f"{ready_rss / mib:.0f} when ready), max "
                        f"{sampler.max_bytes / mib:.0f} MiB (+{growth:.0f}); "
                        f"max by phase: {phases} MiB; "
                        f"{sampler.samples} samples")
    finally:
        if sampler.is_alive():
            sampler.stop()
        server.stop()
    probe.figures["server_exit"] = {"code": server.exit_code,
                                    "stop_s": server.stop_s}
    passed = all(c.passed for c in probe.checks)
    failed = [c.name for c in probe.checks if not c.passed]
    print(f"server stopped (exit {server.exit_code}); log {log_path}")
    print(f"{'PASS' if passed else 'FAIL'}: {len(probe.checks) - len(failed)}"
          f"/{len(probe.checks)} checks passed in {now() - started:.0f} s",
          flush=True)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump({"pass": passed, "checks": [c.__dict__ for c in
                                                  probe.checks],
                       "figures": probe.figures}, f, indent=2)
            f.write("\n")
    if passed and not keep_work_dir:
        shutil.rmtree(work_dir, ignore_errors=True)
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
