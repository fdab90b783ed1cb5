"""One run at a time per output folder: ``<folder>/particlebed.lock``.

The lock is an exclusive ``flock`` on that file, which the kernel drops when the process
ends, however it ends: a lock left by a killed run never blocks (the file may stay; its
content, the holder's process id, host and start time, is only for the message). A second
run on the same folder stops at once with one line naming the holder (:class:`FolderLocked`,
exit status 2 in the CLI). On file systems without ``flock`` the process id is checked
instead: a lock of a process that is no longer running is taken over.

Locks are re-entrant within a process (a study inside ``particlebed run`` locks the folder the
command has locked already).
"""

import os
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from particlebed.errors import ParameterError

LOCK_NAME = "particlebed.lock"
_HELD: dict[str, int] = {}


class FolderLocked(ParameterError):
    """Another run is writing the output folder."""

    def __init__(self, folder: Path, holder: str) -> None:
        super().__init__("out", str(folder), "a folder no other run is using")
        self.args = (
            f"{folder} is in use by another run ({holder}); wait for it to finish, or use "
            f"another --out",
        )


def _describe(text: str) -> str:
    parts = dict(p.split("=", 1) for p in text.split() if "=" in p)
    if "pid" not in parts:
        return "lock file " + LOCK_NAME
    where = "" if parts.get("host") == socket.gethostname() else f" on {parts.get('host')}"
    return f"process {parts['pid']}{where}, since {parts.get('since', '?')}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _stamp(fd: int) -> None:
    text = (
        f"pid={os.getpid()} host={socket.gethostname()} "
        f"since={time.strftime('%Y-%m-%dT%H:%M:%S')}\n"
    )
    os.ftruncate(fd, 0)
    os.pwrite(fd, text.encode(), 0)


def _read(fd: int) -> str:
    try:
        return os.pread(fd, 512, 0).decode(errors="replace")
    except OSError:
        return ""


def _acquire(path: Path) -> int:
    """Open and lock ``path``; returns the descriptor. Raises :class:`FolderLocked`."""
    try:
        import fcntl
    except ImportError:  # not POSIX: the recorded process id is all there is
        fcntl = None
    for _ in range(20):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if fcntl is None:
                raise OSError("no flock")
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _describe(_read(fd))
            os.close(fd)
            raise FolderLocked(path.parent, holder) from None
        except OSError:  # no flock on this file system: check the recorded process instead
            _check_pid(fd, path)
            _stamp(fd)
            return fd
        try:  # a run that just finished may have removed the file we opened: lock the new one
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            old = _read(fd)
            if old.strip():
                print(
                    f"{path}: taking over the lock of a run that ended ({_describe(old)})",
                    file=sys.stderr,
                )
            _stamp(fd)
            return fd
        os.close(fd)
    raise FolderLocked(path.parent, "the lock file keeps changing")


def _check_pid(fd: int, path: Path) -> None:
    text = _read(fd)
    parts = dict(p.split("=", 1) for p in text.split() if "=" in p)
    try:
        pid = int(parts["pid"])
    except (KeyError, ValueError):
        return
    if pid != os.getpid() and parts.get("host") == socket.gethostname() and _alive(pid):
        os.close(fd)
        raise FolderLocked(path.parent, _describe(text))


@contextmanager
def folder_lock(folder: str | Path) -> Iterator[Path]:
    """Hold the lock of output folder ``folder`` (created if missing) for the block. A folder
    the lock created and the block left empty (the run was refused) is removed again."""
    folder = Path(folder)
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    key = str(folder.resolve())
    path = folder / LOCK_NAME
    if key in _HELD:
        _HELD[key] += 1
        try:
            yield path
        finally:
            _HELD[key] -= 1
        return
    fd = _acquire(path)
    _HELD[key] = 1
    try:
        yield path
    finally:
        del _HELD[key]
        path.unlink(missing_ok=True)  # before the lock goes: a waiting run re-opens the path
        os.close(fd)
        if created:
            try:
                folder.rmdir()  # only if empty: nothing was written
            except OSError:
                pass
