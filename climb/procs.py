"""Child processes that die with their parent (Linux ``PR_SET_PDEATHSIG``, via ctypes).

Every helper process climb starts (a sweep's pool workers, the rerun web server of
``climb record --view`` / ``climb replay --serve``) calls `die_with_parent` first: when the
process that started it dies, even by SIGKILL, the kernel sends it `signal`, so nothing
keeps running, recording or holding ports as an orphan. The parent's pid is checked
afterwards (it may have died before the call). Elsewhere than Linux this does nothing
but that check; the pool's workers are then still stopped on Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys

PR_SET_PDEATHSIG = 1


def _load_libc():
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    except OSError:
        return None


_LIBC = _load_libc()  # loaded here, not in a forked child (preexec_fn)


def die_with_parent(parent_pid: int | None = None, sig: int = signal.SIGKILL) -> bool:
    """Ask the kernel to send `sig` to this process when its parent dies; exit now if the
    parent (`parent_pid`, when given) is already gone. True if the kernel agreed."""
    ok = False
    if _LIBC is not None:
        try:
            ok = _LIBC.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
        except AttributeError:
            ok = False
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)  # the parent died before we asked: nobody wants our work
    return ok


def preexec_die_with_parent(sig: int = signal.SIGTERM):
    """A ``preexec_fn`` for `subprocess.Popen`: the child gets `sig` when we die."""
    parent = os.getpid()

    def _preexec() -> None:
        die_with_parent(parent, sig)

    return _preexec
