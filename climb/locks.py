"""OS file locks (``fcntl.flock``): one writer per trial file, one sweep per folder.

Two locks, both released by the kernel when the process that holds them dies (a crash,
SIGKILL), so a lock can never be left behind "stale":

- `PartLock` on a trial's ``NAME.mcap.part``: held by the process that records the trial
  (`climb.record.recorder.TrialRecorder`, `climb.trialfile.TrialWriter` on its own) from
  before the file is truncated until it is renamed to ``NAME.mcap`` or left as a ``.part``.
  A second writer of the same trial refuses in one line (`LockHeld`); a resume asks
  `part_is_live` and never deletes a ``.part`` a live process holds.
- `FolderLock` on ``FOLDER/.climb-sweep.lock``: held by `climb sweep` / `climb paper` for
  the whole run; a second sweep into the same folder refuses in one line (`climb export`
  holds one beside the bag folder it writes, ``.BAG.climb-export.lock``).

`rename_no_replace` finishes a file: it never replaces a file that is already there
(``link`` + ``unlink``, which fails on an existing name; a file system without hard links
falls back to a check and ``os.replace``). `keep_aside` moves a file out of the way under
the first free numbered name (``NAME.stale``, ``NAME.stale.2``, ...): a kept file is
never overwritten by the next one.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from climb.errors import TrialFileError

try:
    import fcntl
except ImportError:  # not POSIX: no locking (documented in docs/recording-format.md)
    fcntl = None  # type: ignore[assignment]

SWEEP_LOCK_NAME = ".climb-sweep.lock"


class LockHeld(TrialFileError):
    """Another live process holds the lock (the message names the file and the process)."""


def _try_flock(fd: int) -> bool:
    if fcntl is None:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        raise
    return True


def _same_file(fd: int, path: Path) -> bool:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    fst = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (fst.st_dev, fst.st_ino)


class PartLock:
    """An exclusive lock on a trial's ``.part`` file, taken before it is truncated.

    ``PartLock(part_path)`` opens (creating, never truncating) and locks the file, then
    truncates it: two writers of one trial can never write it at once. Raises `LockHeld`
    if a live process holds it, `TrialFileError` if it cannot be created. `release`
    (idempotent) closes the descriptor, which drops the lock.
    """

    def __init__(self, part_path: str | Path, *, what: str = "recording") -> None:
        self.path = Path(part_path)
        self.fd: int | None = None
        for _ in range(20):  # the file may be renamed or deleted between open and flock
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as exc:
                raise TrialFileError(f"{self.path}: cannot create ({exc.strerror or exc})") from exc
            if not _try_flock(fd):
                os.close(fd)
                raise LockHeld(f"{self.path}: another climb process is {what} this trial "
                               "now (the file is locked); wait for it to finish or choose "
                               "another --out")
            if _same_file(fd, self.path):
                break
            os.close(fd)  # locked an inode that was renamed away meanwhile: again
        else:
            raise LockHeld(f"{self.path}: the file keeps changing under climb; is another "
                           f"process {what} it?")
        try:
            os.ftruncate(fd, 0)
        except OSError as exc:
            os.close(fd)
            raise TrialFileError(f"{self.path}: cannot create ({exc.strerror or exc})") from exc
        self.fd = fd

    def release(self) -> None:
        fd, self.fd = self.fd, None
        if fd is not None:
            os.close(fd)

    def discard(self) -> None:
        """Remove the (still empty) ``.part`` under the lock, then release: nothing was
        written, so nothing is left behind."""
        if self.fd is not None:
            try:
                if _same_file(self.fd, self.path) and os.fstat(self.fd).st_size == 0:
                    self.path.unlink()
            except OSError:
                pass
        self.release()

    def discard_any(self) -> None:
        """Remove the ``.part`` under the lock whatever it holds (a failed copy), then
        release."""
        if self.fd is not None:
            try:
                if _same_file(self.fd, self.path):
                    self.path.unlink()
            except OSError:
                pass
        self.release()

    def __del__(self) -> None:
        self.release()

    def __enter__(self) -> "PartLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def part_is_live(part_path: str | Path) -> bool:
    """True if a live process holds the lock on `part_path` (it is being written now)."""
    if fcntl is None:
        return False
    try:
        fd = os.open(part_path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return True
        return False
    finally:
        os.close(fd)


def remove_if_not_live(part_path: str | Path) -> bool:
    """Delete `part_path` unless a live process holds it (checked under the lock);
    True if it was deleted (or was not there)."""
    path = Path(part_path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        return True
    try:
        if not _try_flock(fd):
            return False
        if _same_file(fd, path):
            path.unlink()
        return True
    finally:
        os.close(fd)


class FolderLock:
    """An exclusive lock on ``folder / .climb-sweep.lock`` (one sweep per folder), or on
    ``folder / name`` (`climb export`: one writer per bag folder, ``.BAG.climb-export.lock``).

    Raises `LockHeld` naming the holder's process id when another live sweep holds it.
    `release` removes the lock file (under the lock); one left by a killed sweep is
    harmless (nobody holds it) and is taken over by the next sweep.
    """

    def __init__(self, folder: str | Path, *, what: str = "climb sweep",
                 name: str = SWEEP_LOCK_NAME) -> None:
        self.path = Path(folder) / name
        for _ in range(20):
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as exc:
                raise TrialFileError(f"{self.path.parent}: cannot write into this folder "
                                     f"({exc.strerror or exc})") from exc
            if not _try_flock(fd):
                try:
                    holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
                finally:
                    os.close(fd)
                raise LockHeld(f"{self.path.parent}: another {what} (pid {holder}) is writing "
                               "into this folder; wait for it to finish or choose another --out")
            if _same_file(fd, self.path):
                break
            os.close(fd)  # its holder removed it meanwhile: take the new one
        else:
            raise LockHeld(f"{self.path}: the lock file keeps changing; is another {what} running?")
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:
            pass  # the pid is only for the message
        self.fd: int | None = fd

    def release(self) -> None:
        fd, self.fd = self.fd, None
        if fd is not None:
            try:
                if _same_file(fd, self.path):
                    self.path.unlink()
            except OSError:
                pass
            os.close(fd)

    def __enter__(self) -> "FolderLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def rename_no_replace(src: str | Path, dst: str | Path) -> None:
    """Rename `src` to `dst`, failing with `TrialFileError` if `dst` exists (it is never
    replaced: it may be a file another process finished)."""
    src, dst = Path(src), Path(dst)
    try:
        os.link(src, dst)
    except FileExistsError:
        raise TrialFileError(f"{dst}: already exists (finished by another process?)") from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV,
                             errno.EMLINK):
            raise
        if dst.exists():  # no hard links here: check, then rename
            raise TrialFileError(f"{dst}: already exists (finished by another process?)") from None
        os.replace(src, dst)
        return
    os.unlink(src)


def keep_aside(path: str | Path, suffix: str) -> Path:
    """Rename `path` to ``NAME<suffix>``, or, when that is taken (an earlier generation),
    ``NAME<suffix>.2``, ``.3``, ...: the first free name, never replacing a file. Returns
    the new path."""
    path = Path(path)
    for n in range(1, 10_000):
        aside = path.with_name(path.name + suffix + (f".{n}" if n > 1 else ""))
        if aside.exists() or aside.is_symlink():
            continue
        try:
            rename_no_replace(path, aside)
        except TrialFileError:
            continue  # taken meanwhile: the next number
        return aside
    raise TrialFileError(f"{path}: 9999 kept copies ({path.name}{suffix}.N) already; "
                         "delete some")
