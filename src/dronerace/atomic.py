"""Atomic output files: write to a temporary file in the same folder, flush it to disk, rename it over
the target (``os.replace``). A full disk, a crash or ``kill -9`` therefore leaves either the previous
file or the complete new one, never a truncated one; a failed write is a :class:`DroneraceError`
that names the file ("no space left on device writing X").
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from dronerace.errors import DroneraceError

_FULL = (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC), errno.EFBIG)
"""Errors of a disk (or quota, or file-size limit) that is full."""


def write_error(path: Path, exc: OSError, what: str = "") -> DroneraceError:
    """The user-facing error of a failed write of ``path`` (``what``: e.g. "the plot", for the message)."""
    if exc.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)):
        return DroneraceError(f"no space left on device writing {path} (nothing was written there; free some "
                              "space and run it again)")
    if exc.errno == errno.EFBIG:
        return DroneraceError(f"{path}: file too large for this file system or the process's file-size limit "
                              "(nothing was written there)")
    return DroneraceError(f"{path}: cannot write{' ' + what if what else ''} ({exc.strerror or exc})")


@contextmanager
def atomic_path(path: Path, what: str = "") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer a format from the name
    work) to write the whole file to; on a clean exit it is fsynced and renamed over ``path``.

    On any error the temporary file is removed and ``path`` is left as it was; an :class:`OSError`
    becomes a :class:`DroneraceError` naming ``path``.
    """
    path = Path(path)
    try:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
    except OSError as exc:
        raise write_error(path, exc, what) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; outputs are ordinary readable files
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise write_error(path, exc, what) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, data: bytes | str | Callable[[BinaryIO], None], what: str = "") -> Path:
    """Write ``data`` (bytes, text as UTF-8, or a function that writes to a binary file) to ``path``
    atomically (see :func:`atomic_path`). Returns ``path``."""
    with atomic_path(path, what) as tmp, open(tmp, "wb") as f:
        if callable(data):
            data(f)
        else:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)
