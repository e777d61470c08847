"""Writing files so that a reader never sees half of one, and nothing but a file is replaced."""

from __future__ import annotations

import errno
import fcntl
import glob
import hashlib
import os
import shutil
import socket
import stat
import sys
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from pepper_mj.checks import shown


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path``: a regular file (or a new path) is written to a temporary file beside
    it and renamed into place, keeping the file's mode; a symlink keeps being a symlink (what it
    points to is written); a device, FIFO or socket is written through in place, never replaced by
    a file. A file with other hard links is refused: replacing it would split them."""
    target = Path(path)
    if target.is_symlink():
        target = Path(os.path.realpath(target, strict=True))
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


TEMP_NAME_BYTES = 100
"""How much of a file's name its temporary file repeats (a file system takes names of 255 bytes)."""


def _temp_stem(name: str) -> str:
    """The start of a temporary file's name for ``name``: short enough that the whole stays within
    any file system's limit, and still the same for the same name."""
    if len(name.encode()) <= TEMP_NAME_BYTES:
        return f".{name}."
    return f".{name.encode()[:60].decode('utf-8', 'ignore')}-{hashlib.sha256(name.encode()).hexdigest()[:12]}."


def _temp_prefix(name: str, pid: int | None = None) -> str:
    """Temporary files carry their writer's host and pid, so one a killed writer left can be told
    from one being written."""
    return f"{_temp_stem(name)}{socket.gethostname()[:40]}.{os.getpid() if pid is None else pid}."


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale_temps(target: Path) -> None:
    """Remove the temporary files of ``target`` that a writer on this host left when it was killed."""
    mine = f"{_temp_stem(target.name)}{socket.gethostname()[:40]}."
    for tmp in target.parent.glob(glob.escape(mine) + "*.tmp"):
        pid = tmp.name[len(mine):].split(".", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            tmp.unlink(missing_ok=True)


def _replace(target: Path, data: bytes) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        before = target.stat()
    except FileNotFoundError:
        before = None
    if before is not None and before.st_nlink > 1:
        raise OSError(errno.EMLINK, _LINKED.format(before.st_nlink), str(target))
    remove_stale_temps(target)
    fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(target.name), suffix=".tmp", dir=target.parent)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.fchmod(fd, stat.S_IMODE(before.st_mode) if before is not None else 0o666 & ~umask)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


_LINKED = "has {} hard links: replacing it would split them (give another name, or remove the other links)"
_HELD: dict[str, int] = {}
"""FIFOs opened for writing when a command checked its outputs, by path: kept open until written, so
their reader, found then, does not see the end of the stream meanwhile."""


def _open_for_writing(target: Path) -> int:
    """A write descriptor of a device, FIFO or socket; a FIFO nobody reads is an error, not a hang."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK)
    except OSError as err:
        if err.errno == errno.ENXIO:
            raise OSError(errno.ENXIO, "a FIFO with no reader", str(target)) from None
        raise
    return fd


def _write_through(target: Path, data: bytes) -> None:
    """Write into a device, FIFO or socket as it is (a FIFO held since the outputs were checked)."""
    fd = _HELD.pop(str(target), None)
    if fd is None:
        fd = _open_for_writing(target)
    try:
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
    finally:
        os.close(fd)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


STAGING_PREFIX = ".staging-"


@contextmanager
def staged_folder(out: Path, stale: Sequence[str] = (), last: Sequence[str] = ()) -> Iterator[Path]:
    """A folder inside ``out`` to write a set of files into; when the block ends without an error they
    are moved into ``out``, the names in ``last`` (the report that points at the rest) after all the
    others, and files matching ``stale`` that the new set does not have are removed. Until then
    ``out`` holds the earlier set, whole; a set a killed run left half-written is removed the next
    time. Hold ``out``'s :class:`FolderLock` around it."""
    out.mkdir(parents=True, exist_ok=True)
    for left in out.glob(STAGING_PREFIX + "*"):
        shutil.rmtree(left, ignore_errors=True)
    staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
    try:
        yield staging
        new = {path.name for path in staging.iterdir()}
        for pattern in stale:
            for old in out.glob(pattern):
                if old.name not in new and old.is_file():
                    old.unlink()
        for name in sorted(new, key=lambda n: n in last):
            _place(staging / name, out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _place(staged: Path, dest: Path) -> None:
    """Move a staged file to ``dest`` as :func:`atomic_write_bytes` writes one: a new name is renamed
    into place; an existing file keeps its mode, a symlink stays one (its target is written), a file
    with other hard links is refused."""
    if not dest.is_symlink() and not dest.exists():
        os.replace(staged, dest)
    else:
        atomic_write_bytes(dest, staged.read_bytes())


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
    is needed (or the reverse), a parent that is a file, a place this user cannot write, a symlink
    that loops, a name longer than the file system takes, a read-only file, a file with other hard
    links (in a folder, a file of it with other hard links), a FIFO nobody reads (one that is read is held
    open until it is written)."""
    if path is None:
        return
    target = Path(path)
    _check_name_lengths(target, flag)
    try:
        os.stat(target)
    except OSError as err:  # a missing path, one through a file or too long a name: said below
        if err.errno == errno.ELOOP:
            raise ValueError(f"{flag} {target} is a symlink loop") from None
    if target.is_symlink() and target.exists():
        target = Path(os.path.realpath(target))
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
    if folder or not target.exists() or target.is_file():  # what is written beside it, then renamed into place
        _probe(ancestor if folder or not target.exists() else target.parent, target, flag)
    if folder:
        _check_linked_files(target, flag)
    if folder or not target.exists():
        return
    mode = target.stat()
    if stat.S_ISCHR(mode.st_mode) and (os.major(mode.st_rdev), os.minor(mode.st_rdev)) == FULL_DEVICE:
        raise ValueError(f"{flag} {target} refuses every write (no space left on device): give a file")
    if stat.S_ISREG(mode.st_mode):
        if not mode.st_mode & stat.S_IWUSR:  # (the mode, not os.access: root may write anything)
            raise ValueError(f"{flag} {target} is read-only: make it writable, or give another name")
        if mode.st_nlink > 1:
            raise ValueError(f"{flag} {target} {_LINKED.format(mode.st_nlink)}")
    elif stat.S_ISFIFO(mode.st_mode) and str(target) not in _HELD:
        try:
            _HELD[str(target)] = _open_for_writing(target)
        except OSError as err:
            raise ValueError(f"{flag} {target}: {err.strerror}") from None


def _check_linked_files(folder: Path, flag: str) -> None:
    """A folder's files are replaced by a command's new set: one with other hard links would be split."""
    if not folder.is_dir():
        return
    for entry in os.scandir(folder):
        if entry.is_file(follow_symlinks=False) and not entry.name.startswith("."):
            links = entry.stat(follow_symlinks=False).st_nlink
            if links > 1:
                raise ValueError(f"{flag} {folder}: {entry.name} {_LINKED.format(links)}")


FULL_DEVICE = (1, 7)
"""Linux's /dev/full (a character device: major 1, minor 7), which answers every write with ENOSPC."""


def _probe(folder: Path, target: Path, flag: str) -> None:
    """Make and remove a file in ``folder``: the permission bits say nothing to root, nor of a file system
    that is read-only or takes no files (/proc, /sys)."""
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".pepper_mj-probe-")
    except OSError as err:
        raise ValueError(f"{flag} {target}: cannot write in {folder} ({err.strerror})") from None
    os.close(handle)
    os.unlink(name)


def _check_name_lengths(target: Path, flag: str) -> None:
    """Refuse a path with a name longer than its file system takes (before anything looks it up)."""
    parts = target.absolute().parts
    existing = next(Path(*parts[:n]) for n in range(len(parts), 0, -1) if os.path.exists(Path(*parts[:n])))
    longest = os.pathconf(existing, "PC_NAME_MAX")
    for part in parts:
        if len(part.encode()) > longest:
            raise ValueError(f"{flag} {target}: the name {part[:20]}... is {len(part.encode())} bytes, longer than "
                             f"this file system takes ({longest})")


def bundled_files(*folders: Path) -> dict[str, Path]:
    """The TOML files of the first of ``folders`` that holds any, by name: a wheel's copy inside the
    package first, then a checkout's folder (the bundled scene files, the bundled halls)."""
    for folder in folders:
        files = sorted(folder.glob("*.toml"))
        if files:
            return {f.stem: f for f in files}
    return {}


def existing_file(path: str | os.PathLike[str], kind: str, error: type[ValueError] = ValueError) -> Path:
    """``path`` if it is a regular file (or a link to one); otherwise ``error`` in one line saying what
    it is instead (``kind``: what the file should be, as the message says it)."""
    file = Path(path)
    if file.is_file():
        return file
    if not file.exists():
        raise error(f"{shown(file)}: no such {kind}")
    what = "a folder" if file.is_dir() else "a FIFO" if file.is_fifo() else "a device" if (
        file.is_char_device() or file.is_block_device()) else "not a regular file"
    raise error(f"{shown(file)} is {what}, not a {kind}")


def named_file(value: str | os.PathLike[str], bundled: dict[str, Path], error: type[ValueError], kind: str) -> Path:
    """``value`` as an existing file, or the name of a bundled one; otherwise ``error`` in one line
    (``kind``: what the file is, as the message says it)."""
    file = Path(value)
    if file.exists():
        return existing_file(file, kind, error)
    if file.suffix == "" and len(file.parts) == 1:
        if file.name in bundled:
            return bundled[file.name]
        raise error(f"unknown {kind} {str(value)!r}: give a path or one of {', '.join(bundled)}")
    raise error(f"{shown(file)}: no such {kind}")
