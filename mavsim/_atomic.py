"""Atomic file writes (docs/model.md 9): a temporary file beside the target, renamed over it.

Readers see the old file or the complete new one, never a partial file, and a killed
process leaves at most a hidden ``.NAME.*`` temporary file, which readers ignore. Folders
are replaced as a whole the same way (:func:`replace_folder`), output folders are checked
for writability before any work (:func:`check_writable`) and locked while a process
writes them (:func:`lock_folder`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from mavsim.errors import InputError, MavsimError, OutputError

#: errno values that mean "the disk is full", as opposed to "you may not write here".
DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)})
#: The hidden lock file of a locked folder.
LOCK_FILE = ".lock"

# The process umask, read once: os.umask can only be read by setting it.
_UMASK = os.umask(0)
os.umask(_UMASK)


def fsync_dir(folder: Path) -> None:
    """Make a rename in ``folder`` durable (not possible on every platform)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; when the block succeeds it replaces ``path``.

    Missing parent folders are created. The file gets the usual permissions of a new file
    (``0o666`` less the umask), not ``tempfile``'s private ``0o600``. On an exception the
    temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=suffix)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_UMASK)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(target.parent)


def write_bytes_atomic(data: bytes, path: str | os.PathLike[str]) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(text: str, path: str | os.PathLike[str]) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically; return the path."""
    return write_bytes_atomic(text.encode("utf-8"), path)


def is_disk_full(exc: BaseException) -> bool:
    """True for an ``OSError`` that says the disk (or the quota) is full."""
    return isinstance(exc, OSError) and exc.errno in DISK_FULL_ERRNOS


def output_error(exc: OSError, option: str, path: str | os.PathLike[str]) -> MavsimError:
    """The one-line error of a failed write: exit 1 for a full disk, else exit 2.

    A full disk is the environment's fault (:class:`~mavsim.errors.OutputError`); a folder
    that cannot be written (permissions, read-only file system, not a folder) is bad input
    (:class:`~mavsim.errors.InputError`) that names the option.
    """
    reason = exc.strerror or type(exc).__name__
    if is_disk_full(exc):
        return OutputError(f"{option} {path}: the disk is full ({reason}); free space, then retry")
    return InputError(f"{option} {path}: cannot write there ({reason}); choose another {option}")


def check_writable(folder: str | os.PathLike[str], option: str = "output folder") -> None:
    """Check, before any work, that files can be created in ``folder`` (or where it will be).

    Nothing is left behind: a missing folder is not created; its nearest existing parent
    is probed with a temporary file, removed at once.

    Raises
    ------
    InputError
        If ``folder`` is a file, or the folder (or its parent) cannot be written.
    OutputError
        If the disk is full.
    """
    target = Path(folder)
    if target.exists() and not target.is_dir():
        raise InputError(f"{option} {target}: exists and is not a folder")
    probe_dir = target
    while not probe_dir.exists():
        if probe_dir.parent == probe_dir:
            break
        probe_dir = probe_dir.parent
    if not probe_dir.is_dir():
        raise InputError(f"{option} {target}: {probe_dir} is not a folder")
    try:
        fd, name = tempfile.mkstemp(dir=probe_dir, prefix=".mavsim-probe.", suffix=".tmp")
        try:
            os.write(fd, b"x")  # an empty file may be created even on a full disk
        finally:
            os.close(fd)
            os.unlink(name)
    except OSError as exc:
        raise output_error(exc, option, target) from None


@contextlib.contextmanager
def lock_folder(folder: str | os.PathLike[str], what: str = "output folder") -> Iterator[Path]:
    """Hold an exclusive lock on ``folder`` (created if missing) for the ``with`` block.

    The lock is a ``flock`` on ``folder/.lock``, which holds the owner's pid. The kernel
    releases it when the process ends, however it ends (even ``kill -9``), so a lock is
    never stale; the file itself stays and is harmless.

    Raises
    ------
    InputError
        If another process holds the lock (naming its pid), or the folder cannot be made.
    """
    import fcntl

    target = Path(folder)
    try:
        target.mkdir(parents=True, exist_ok=True)
        fd = os.open(target / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise output_error(exc, what, target) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            raise InputError(
                f"{what} {target}: locked by another mavsim process (pid {holder}) that "
                "is writing it; wait for it to end or choose another folder"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield target
    finally:
        os.close(fd)  # releases the flock


def _sibling(target: Path, tag: str) -> Path:
    return target.parent / f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.{tag}"


def _copy_entry(src: Path, dst: Path) -> None:
    if src.is_dir() and not src.is_symlink():
        shutil.copytree(src, dst, symlinks=True)
    else:
        try:
            os.link(src, dst, follow_symlinks=False)  # no copy of the data
        except OSError:
            shutil.copy2(src, dst, follow_symlinks=False)


def replace_folder(
    target: str | os.PathLike[str],
    fill: Callable[[Path], None],
    keep: Callable[[str], bool] | None = None,
) -> Path:
    """Replace (or create) the folder ``target`` as a whole.

    ``fill(tmp)`` writes every file into a temporary sibling folder; only when it returns
    does that folder take the place of ``target`` (the old one is moved aside, then
    removed). A failure anywhere before leaves ``target`` as it was and removes the
    temporary folder, so ``target`` never mixes files of two runs. Entries of the old
    folder whose name ``keep`` accepts (e.g. the user's own notes) are carried over into
    the new one (hard links or copies, so the old folder stays whole until the swap).

    Returns
    -------
    pathlib.Path
        ``target``.
    """
    out = Path(target)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = _sibling(out, "tmp")
    # os.mkdir (not mkdtemp, which makes 0o700 folders) keeps the user's umask.
    os.mkdir(tmp)
    try:
        fill(tmp)
        if out.is_dir() and keep is not None:
            for entry in sorted(out.iterdir()):
                if keep(entry.name) and not (tmp / entry.name).exists():
                    _copy_entry(entry, tmp / entry.name)
        if out.exists():
            old = _sibling(out, "old")
            os.rename(out, old)
            try:
                os.rename(tmp, out)
            except BaseException:
                os.rename(old, out)  # put the old folder back
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    fsync_dir(out.parent)
    return out
