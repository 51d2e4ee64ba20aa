"""Atomic file writes: a temporary file beside the target, renamed onto it on success
(removed on failure, so the target is either the old file or the whole new one), with
the permissions a plain ``open`` would give.

A leaf module (it imports nothing of the package but its errors), so that every layer
can write atomically; :mod:`reachpark.io` re-exports its names.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path as FsPath
from typing import TYPE_CHECKING

from reachpark.errors import OutputError

__all__ = ["atomic_path", "file_mode", "umask", "write_text"]

if TYPE_CHECKING:
    pass


def umask() -> int:
    """The process's umask (read without changing it)."""
    umask = os.umask(0o022)
    os.umask(umask)
    return umask


def file_mode() -> int:
    """Permissions of a new file under the umask (``0o666 & ~umask``)."""
    return 0o666 & ~umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, fsync: bool = False) -> Iterator[FsPath]:
    """A temporary path to write ``path`` through, renamed onto it on success.

    The temporary file is unique (concurrent writers never share one), lies in the
    target's directory (so the rename is atomic) and keeps the target's suffix (for
    writers that choose the format by it, such as ``numpy.savez`` or matplotlib). On an
    exception it is removed and the target is left as it was.

    Parameters
    ----------
    path : path
        The file to (re)place; its parent directories are created.
    fsync : bool
        Flush the data to disk before the rename (outputs that must survive a crash).

    Raises
    ------
    OutputError
        ``path`` is a directory.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('hello', ['a.txt'])
    """
    p = FsPath(path)
    if p.is_dir():
        raise OutputError(f"{p}: is a directory; expected a file name")
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=p.parent, prefix=f".{p.stem}.", suffix=f".tmp{p.suffix}")
    os.close(fd)
    tmp = FsPath(name)
    try:
        yield tmp
        if not tmp.is_file():
            raise OSError(f"{tmp}: the writer did not create the file")
        if fsync:
            with tmp.open("rb+") as fh:
                os.fsync(fh.fileno())
        os.chmod(tmp, file_mode())
        os.replace(tmp, p)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | os.PathLike[str], text: str, *, fsync: bool = False) -> None:
    """Write a UTF-8 text file atomically (see :func:`atomic_path`)."""
    with atomic_path(path, fsync=fsync) as tmp:
        tmp.write_text(text, encoding="utf-8")
