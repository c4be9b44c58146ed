"""Starting and stopping a real mugl-server for the Python tests: loopback,
port 0 (the ports come from its first log line, event=server_started), a
bounded wait for the model, and a stop by the PID of the process started.
Used by conftest.py only; one ServerProcess per test session."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import time

import grpc

STARTUP_TIMEOUT_S = 90.0
STOP_TIMEOUT_S = 15.0


class ServerProcess:
    def __init__(self, binary: str, checkpoint: str, log_path: str,
                 extra_args=()):
        self.log_path = log_path
        self._log = open(log_path, "wb")
        self.process = subprocess.Popen(
            [binary, f"--checkpoint={checkpoint}", "--address=127.0.0.1:0",
             "--admin_address=127.0.0.1:0", "--metrics_host=127.0.0.1",
             "--metrics_port=0", "--drain_timeout_s=5",
             "--drain_linger_ms=0", *extra_args],
            stdout=subprocess.DEVNULL, stderr=self._log,
            stdin=subprocess.DEVNULL)
        try:
            self.port, self.admin_port = self._wait_for_ports()
            self._wait_for_model()
        except BaseException:
            self.stop()
            raise

    @property
    def target(self) -> str:
        return f"127.0.0.1:{self.port}"

    @property
    def admin_target(self) -> str:
        return f"127.0.0.1:{self.admin_port}"

    def log(self) -> str:
        with open(self.log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    def _wait_for_ports(self) -> tuple[int, int]:
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"mugl-server exited with "
                                   f"{self.process.returncode}:\n{self.log()}")
            match = re.search(r"event=server_started .*?\bport=(\d+) .*?"
                              r"\badmin_port=(\d+)", self.log())
            if match:
                return int(match.group(1)), int(match.group(2))
            time.sleep(0.05)
        raise RuntimeError(f"mugl-server did not start in "
                           f"{STARTUP_TIMEOUT_S} s:\n{self.log()}")

    def _wait_for_model(self) -> None:
        # The server listens before its model is loaded; GetModelInfo is
        # UNAVAILABLE until then. Plain gRPC here, not the package under test.
        from mugl_client._proto import motion_pb2, motion_pb2_grpc
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        with grpc.insecure_channel(self.target) as channel:
            stub = motion_pb2_grpc.MotionGeneratorStub(channel)
            while time.monotonic() < deadline:
                try:
                    stub.GetModelInfo(motion_pb2.GetModelInfoRequest(),
                                      timeout=5)
                    return
                except grpc.RpcError as e:
                    if e.code() != grpc.StatusCode.UNAVAILABLE:
                        raise
                if self.process.poll() is not None:
                    raise RuntimeError(f"mugl-server exited:\n{self.log()}")
                time.sleep(0.1)
        raise RuntimeError(f"no model after {STARTUP_TIMEOUT_S} s:\n"
                           f"{self.log()}")

    def stop(self) -> None:
        """SIGTERM to the PID started, SIGKILL after STOP_TIMEOUT_S."""
        if self.process.poll() is None:
            os.kill(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.kill(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=STOP_TIMEOUT_S)
        self._log.close()
