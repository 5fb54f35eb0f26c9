"""Output files that are whole or absent: written under a short hidden temporary name in the
same folder, renamed only when complete, removed when writing fails.

A full disk, a read-only folder or a name too long then gives one line (the caller's
`ClimbError` subclass, naming the file and what to do) and never an empty or truncated
file under the final name. The temporary name (``.climb-XXXXXXXX.part``) is short, so
any final name the file system accepts works (a 250-character name too).
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path
from typing import Callable

from climb.errors import ClimbError

#: The longest file name (bytes) of a path component on the common file systems.
NAME_MAX = 255


def os_error_hint(exc: OSError) -> str:
    """What to do about an OSError met while writing an output (a short clause)."""
    return {errno.ENOSPC: "the disk is full: free some space or choose another --out",
            errno.EDQUOT: "the disk quota is used up: free some space or choose another --out",
            errno.EROFS: "the file system is read-only: choose another --out",
            errno.EACCES: "no permission to write there: choose another --out",
            errno.EPERM: "no permission to write there: choose another --out",
            errno.ENAMETOOLONG: f"a name is longer than the file system allows "
                                f"({NAME_MAX} bytes per name): choose a shorter one",
            }.get(exc.errno or 0, "")


def describe_os_error(exc: OSError) -> str:
    text = exc.strerror or str(exc)
    hint = os_error_hint(exc)
    return f"{text}; {hint}" if hint else text


def write_output(path: str | Path, write: Callable[[Path], object], *, what: str,
                 error: type[ClimbError] = ClimbError) -> Path:
    """Call ``write(tmp_path)`` to write the file, then rename it to `path`; on any failure
    remove the temporary file and raise `error` (one line) for an OSError or a library
    error that wraps one. Returns `path`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=".climb-", suffix=".part", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise error(f"{path}: cannot write {what} ({describe_os_error(exc)})") from exc
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise error(f"{path}: cannot write {what} ({describe_os_error(exc)})") from exc
    except ClimbError:
        raise
    except Exception as exc:  # e.g. polars' ComputeError around "No space left on device"
        text = " ".join(str(exc).split())[:200] or type(exc).__name__
        if disk_is_full(path.parent) and "space" not in text:
            # a library that says something else ("parquet: File out of specification:
            # Invalid thrift") when its writes failed for want of space
            text = f"{os_error_hint(OSError(errno.ENOSPC, ''))}; the library said: {text}"
        raise error(f"{path}: cannot write {what} ({text})") from exc
    finally:
        try:
            tmp.unlink()
        except FileNotFoundError:
            pass
        except OSError:
            pass
    return path


#: Free space (bytes) below which a failed write is put down to a full disk.
FULL_DISK_BYTES = 1 << 20


def disk_is_full(folder: str | Path) -> bool:
    """Less than `FULL_DISK_BYTES` free for this user in the file system of `folder`."""
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return False
    return st.f_bavail * st.f_frsize < FULL_DISK_BYTES


def write_text(path: str | Path, text: str, *, what: str,
               error: type[ClimbError] = ClimbError) -> Path:
    return write_output(path, lambda p: p.write_text(text, encoding="utf-8"), what=what,
                        error=error)


def write_bytes(path: str | Path, data: bytes, *, what: str,
                error: type[ClimbError] = ClimbError) -> Path:
    return write_output(path, lambda p: p.write_bytes(data), what=what, error=error)


def long_component(path: str | Path) -> str | None:
    """The first component of `path` longer than `NAME_MAX` bytes, else None."""
    for part in Path(path).parts:
        if len(os.fsencode(part)) > NAME_MAX:
            return part
    return None
