"""Safe file writes: nothing a user made is replaced unasked, and never half-written.

One rule for every output of every command
(:func:`morph_app.io.outputs.check_outputs`, issue 33): ``--out``,
``--json``, ``--frames`` and its ``frames.json`` are checked together before any work —
an existing file needs ``--overwrite``; an input (curves, clips, a ``--landmarks`` file) is
never replaced whatever the flags; two outputs may not name one file; folders, sockets,
missing or read-only folders and names longer than the file system takes are refused. The
collection commands' ``--cache`` adds its read-or-create check
(``morph_app.collections.cache.check_cache_file``).

A regular file is written atomically: a temporary file in a private folder (0700, a fresh
name) beside the destination, fsync, then ``os.replace`` (atomic on POSIX and Windows
when both share a file system, which is why the temporary file sits beside the
destination). A crash or an exception at any point leaves either the old file or the new
one, and a tool that opens the temporary file by name cannot be sent through a planted
link. Autosaves use :func:`private_write_bytes` (owner-only, a link at the destination is
replaced, never followed).

A character device or a FIFO (``/dev/null``, ``/dev/stdout``, a named pipe) holds nothing
that could be lost, so it is written in place, never replaced by a rename (which would put a
plain file where the device node was). Sockets, block devices and other special files are
refused. An output that is one of the command's own inputs is refused even when overwriting
is allowed. Every failure of the operating system while writing (a full disk, a read-only
folder, ``/dev/full``) is an :class:`InputError` naming the path.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from ..core.errors import InputError

__all__ = ["atomic_target", "atomic_write_bytes", "atomic_write_text", "check_output_file",
           "check_not_input", "check_name_length", "is_stream", "os_errors",
           "private_write_bytes"]

#: the longest file name (in bytes) most file systems take, when the folder does not say
NAME_MAX = 255


def is_stream(path) -> bool:
    """Whether ``path`` is a character device or a FIFO (written in place, not replaced)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)  # hard links and symbolic links included
    except OSError:  # one of them does not exist (yet): compare the resolved names
        return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))


def check_not_input(path, inputs: Iterable = ()) -> None:
    """Refuse an output ``path`` that is one of ``inputs`` (whatever ``--overwrite`` says).

    Raises
    ------
    InputError
        "would replace the input NAME".
    """
    path = Path(path)
    for inp in inputs:
        if inp is not None and _same_file(path, Path(inp)):
            raise InputError(f"{path}: would replace the input {inp}; choose another output")


def check_name_length(path) -> None:
    """Refuse a file name longer than its folder's file system takes (``ENAMETOOLONG``)."""
    path = Path(path)
    most = NAME_MAX
    try:
        most = os.pathconf(path.parent if str(path.parent) else ".", "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):  # no pathconf (Windows), missing folder
        pass
    size = len(os.fsencode(path.name))
    if size > most:
        raise InputError(f"{str(path)[:80]}…: the file name is {size} bytes, longer than the "
                         f"{most} this file system takes")


def _check_special(path: Path) -> None:
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return
    if stat.S_ISDIR(mode):
        raise InputError(f"{path}: is a folder, expected a file name")
    if not (stat.S_ISREG(mode) or stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
        kind = ("a socket" if stat.S_ISSOCK(mode) else
                "a block device" if stat.S_ISBLK(mode) else "a special file")
        raise InputError(f"{path}: is {kind}; cannot write a file there")


def check_output_file(path, *, overwrite: bool, inputs: Iterable = ()) -> Path:
    """Validate a destination file before anything is computed or written.

    Parameters
    ----------
    path : str or Path
    overwrite : bool
        Whether an existing regular file may be replaced. Character devices and FIFOs are
        written in place and need no permission (nothing in them can be lost).
    inputs : iterable of paths
        The command's input files; an output that is one of them is always refused.

    Raises
    ------
    InputError
        The output is an input, a folder, a socket or block device; its folder is missing or
        not writable; or the file exists and ``overwrite`` is false.
    """
    path = Path(path)
    check_not_input(path, inputs)
    check_name_length(path)
    _check_special(path)
    if is_stream(path):
        return path
    if not path.parent.is_dir():
        raise InputError(f"{path}: the folder {path.parent} does not exist")
    if path.exists() and not overwrite:
        raise InputError(
            f"{path}: file exists (allow overwriting, e.g. --overwrite, to replace it)")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise InputError(f"{path}: the folder {path.parent} is not writable")
    return path


@contextmanager
def os_errors(path, action: str = "write") -> Iterator[None]:
    """Turn an ``OSError`` raised inside the block into an :class:`InputError` naming ``path``."""
    try:
        yield
    except OSError as exc:
        raise InputError(f"{path}: cannot {action} ({exc.strerror or exc})") from None


def _default_mode() -> int:
    # mkstemp creates 0600 files; give the result the permissions a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _fsync_dir(folder: Path) -> None:
    # makes the rename itself durable; not possible (nor needed) on Windows
    if os.name == "nt":
        return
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


@contextmanager
def atomic_target(path) -> Iterator[Path]:
    """Yield a path to write; on success the result is at ``path``.

    For a regular (or not yet existing) file the yielded path is a temporary file beside
    ``path`` that replaces it on success; it keeps the destination's suffix, so tools that
    pick a format by extension (ffmpeg, Pillow) write the right thing. A symbolic link is
    followed (the file it points to is replaced, the link stays). For a character device or
    FIFO the yielded path is ``path`` itself, written in place.

    Raises
    ------
    InputError
        The destination cannot take a file (see :func:`check_output_file`), or writing
        failed (``OSError`` inside the block): the temporary file is removed and ``path`` is
        left as it was.

    Examples
    --------
    >>> with atomic_target("out.gif") as tmp:          # doctest: +SKIP
    ...     image.save(tmp)
    """
    path = Path(path)
    _check_special(path)
    if is_stream(path):
        with os_errors(path):
            yield path
        return
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    if not path.parent.is_dir():
        raise InputError(f"{path}: the folder {path.parent} does not exist")
    with os_errors(path.parent, "write in the folder"):
        # a private folder (0700, a fresh name) beside the destination: a tool that opens
        # the temporary file by name (ffmpeg, Pillow) cannot be sent through a link that
        # someone with write access to the folder planted there
        private = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.",
                                        suffix=".tmp"))
        tmp = private / path.name
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    try:
        with os_errors(path):
            yield tmp
            mode = path.stat().st_mode & 0o777 if path.exists() else _default_mode()
            os.chmod(tmp, mode)
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        _remove_private(private)
    _fsync_dir(path.parent)


def _remove_private(folder: Path) -> None:
    # what a failed tool left in the private folder, then the folder itself
    try:
        for left in folder.iterdir():
            left.unlink(missing_ok=True)
        folder.rmdir()
    except OSError:
        pass


def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (a device or FIFO in place); returns the path."""
    with atomic_target(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
    return Path(path)


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def private_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` atomically to ``path``, readable by the owner only, following no link.

    For files in folders others can write (autosaves): the temporary file is created with
    ``O_EXCL`` and mode 0600 under a random name (a link planted there is not followed),
    and the rename replaces the directory entry ``path`` itself — a symbolic link planted
    at ``path`` is replaced, never the file it points to.

    Raises
    ------
    InputError
        ``path`` is a folder, or writing failed (the old file stays as it was).
    """
    path = Path(path)
    check_name_length(path)
    if path.is_dir() and not path.is_symlink():
        raise InputError(f"{path}: is a folder, expected a file name")
    if not path.parent.is_dir():
        raise InputError(f"{path}: the folder {path.parent} does not exist")
    with os_errors(path.parent, "write in the folder"):
        fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                        suffix=".tmp")  # 0600, O_EXCL
    try:
        with os_errors(path):
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path
