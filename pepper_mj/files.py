"""Writing files so that a reader never sees half of one, and nothing but a file is replaced."""

from __future__ import annotations

import errno
import fcntl
import os
import stat
import tempfile
from pathlib import Path


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path``: a regular file (or a new path) is written to a temporary file beside
    it and renamed into place; a symlink keeps being a symlink (what it points to is written); a
    device, FIFO or socket is written through in place, never replaced by a file."""
    target = Path(path)
    if target.is_symlink():
        target = target.resolve()
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    if mode is None or stat.S_ISREG(mode):
        _replace(target, data)
    elif stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a directory, not a file to write", str(path))
    else:
        _write_through(target, data)


def _replace(target: Path, data: bytes) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_through(target: Path, data: bytes) -> None:
    """Write into a device, FIFO or socket as it is; a FIFO nobody reads is an error, not a hang."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as err:
        if err.errno == errno.ENXIO:
            raise OSError(errno.ENXIO, "a FIFO with no reader", str(target)) from None
        raise
    try:
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    finally:
        os.close(fd)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


LOCK_NAME = ".lock"


class FolderLocked(ValueError):
    """Another process holds a run folder."""


class FolderLock:
    """An OS lock (``flock``) on ``folder/.lock`` for as long as a process writes into the folder; the
    file names its holder (pid, host, command), and the lock ends with the process, however it ends."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        self.folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.folder / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 4096).decode("utf-8", "replace").strip() or "another process"
            os.close(fd)
            raise FolderLocked(f"{self.folder} is in use by {holder} (lock {self.folder / LOCK_NAME}); wait for it "
                               "to finish or use another folder") from None
        import socket
        import sys

        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}: {' '.join(sys.argv)}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def check_unlocked(folder: str | os.PathLike[str]) -> None:
    """Raise :class:`FolderLocked` if a process holds ``folder`` now (a probe: nothing is kept)."""
    if (Path(folder) / LOCK_NAME).exists():
        FolderLock(folder).acquire().release()


def check_output(path: str | os.PathLike[str] | None, flag: str, folder: bool = False) -> None:
    """Refuse an output path that cannot be written, before any work is done: a file where a folder
    is needed (or the reverse), a parent that is a file, or a place this user cannot write."""
    if path is None:
        return
    target = Path(path)
    if target.exists():
        if folder and not target.is_dir():
            raise ValueError(f"{flag} {target} exists and is not a folder")
        if not folder and target.is_dir():
            raise ValueError(f"{flag} {target} is a folder; give a file name")
    ancestor = target if folder else target.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ValueError(f"{flag} {target}: {ancestor} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {target}: cannot write in {ancestor}")
