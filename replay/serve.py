"""Run the rerun CLI: the native viewer on an .rrd, or a web viewer + gRPC server.

`Server` is a context manager around ``rerun --serve-web --bind ADDR ...``: it starts the
process, waits (bounded) until both ports accept connections, and stops the process group
(terminate, then kill) on exit; `Server.send(data)` pushes a replay into it, where it stays
for every browser that connects. Used by ``climb replay --serve``, the browser test and the
screenshot script.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from climb.procs import preexec_die_with_parent
from climb.errors import ReplayError
from climb.replay import rerun_io

LOOPBACK = "127.0.0.1"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("RERUN_ANALYTICS", "0")
    return env


def free_port(host: str = LOOPBACK) -> int:
    """A TCP port free on `host` right now (for tests and scripts)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _port_open(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=0.5):
            return True
    except OSError:
        return False


def _client_host(bind: str) -> str:
    """Where a client on this machine reaches a server bound to `bind`."""
    return LOOPBACK if bind in ("0.0.0.0", "::", "") else bind


@dataclass
class Server:
    """``rerun --serve-web`` bound to `bind`; use as a context manager."""

    bind: str = LOOPBACK
    web_port: int = 9090
    grpc_port: int = 9876
    startup_timeout_s: float = 30.0
    log_path: Path | None = None
    """Where the server's stdout/stderr go (default: discarded)."""
    proc: subprocess.Popen | None = field(default=None, init=False)

    @property
    def url(self) -> str:
        return rerun_io.viewer_url(host=_client_host(self.bind), web_port=self.web_port,
                                   grpc_port=self.grpc_port)

    def start(self) -> "Server":
        cmd = rerun_io.serve_command(bind=self.bind, web_port=self.web_port,
                                     grpc_port=self.grpc_port)
        out = open(self.log_path, "wb") if self.log_path else subprocess.DEVNULL
        try:
            self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out,
                                         stderr=subprocess.STDOUT, env=_env(),
                                         start_new_session=True,
                                         preexec_fn=preexec_die_with_parent())
        except OSError as exc:
            raise ReplayError(f"cannot start {cmd[0]}: {exc.strerror}") from exc
        finally:
            if self.log_path:
                out.close()  # type: ignore[union-attr]
        try:
            self._wait_ready()
        except BaseException:  # not ready, Ctrl-C, SIGTERM: leave no server behind
            self.stop()
            raise
        return self

    def _wait_ready(self) -> None:
        assert self.proc is not None
        host = _client_host(self.bind)
        deadline = time.monotonic() + self.startup_timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise ReplayError(f"rerun --serve-web exited with code {self.proc.returncode} at "
                                  f"start; is port {self.web_port} or {self.grpc_port} in use? "
                                  "(--web-port, --grpc-port)")
            if _port_open(host, self.web_port) and _port_open(host, self.grpc_port):
                return
            time.sleep(0.1)
        raise ReplayError(f"rerun --serve-web did not open ports {self.web_port} and "
                          f"{self.grpc_port} within {self.startup_timeout_s:g} s")

    def send(self, data) -> None:
        """Push a `replay.columns.ReplayData` to the server (it keeps it for late viewers)."""
        rerun_io.send_grpc(data, rerun_io.grpc_url(host=_client_host(self.bind),
                                                   grpc_port=self.grpc_port))

    def wait(self) -> int:
        assert self.proc is not None
        return self.proc.wait()

    def stop(self, timeout_s: float = 5.0) -> None:
        """Terminate the server (its whole process group), kill it if it lingers."""
        proc, self.proc = self.proc, None
        if proc is None or proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=timeout_s)

    def __enter__(self) -> "Server":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def open_viewer(rrd: Path) -> int:
    """Open `rrd` in the native rerun viewer and wait until it is closed; its exit code."""
    cmd = rerun_io.viewer_command(rrd)
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=_env())
    except OSError as exc:
        raise ReplayError(f"cannot start {cmd[0]}: {exc.strerror}") from exc
    try:
        return proc.wait()
    except KeyboardInterrupt:
        proc.terminate()
        proc.wait(timeout=5)
        raise


def viewer_process(timeout_s: float = 30.0) -> str:
    """Start the native rerun viewer (its gRPC server on 127.0.0.1, a free port), left
    open for the user; return the URL to stream to."""
    port = free_port()
    cmd = [rerun_io.rerun_executable(), "--bind", LOOPBACK, "--port", str(port)]
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=_env(), start_new_session=True)
    except OSError as exc:
        raise ReplayError(f"cannot start {cmd[0]}: {exc.strerror}") from exc
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise ReplayError(f"the rerun viewer exited with code {proc.returncode} at start")
        if _port_open(LOOPBACK, port):
            return rerun_io.grpc_url(host=LOOPBACK, grpc_port=port)
        time.sleep(0.1)
    raise ReplayError(f"the rerun viewer did not open port {port} within {timeout_s:g} s")
