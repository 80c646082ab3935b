"""Atomic output files: write to a temporary file in the same folder, flush it to disk, rename it over
the target (``os.replace``). A full disk, a crash or ``kill -9`` therefore leaves either the previous
file or the complete new one, never a truncated one; a failed write is a :class:`WriteError`
that names the file ("no space left on device writing X"). A temporary file is named
``.<name>.<random>.tmp<suffix>`` (the suffix kept for writers that infer a format from it; a long
name's stem is cut so that the temporary name fits the file system's limit), so a caller can find
the ones a ``kill -9`` left with :func:`temp_glob` (``learn.checkpoint.remove_partial_saves``).
:func:`check_output_folder` is the check an output option makes before any work: its folder exists.
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from dronerace.cfg import clip
from dronerace.errors import DroneraceError


class WriteError(DroneraceError):
    """A file could not be written (most often: no space left on the device); names the file."""


NO_SPACE = {errno.ENOSPC: "no space left on device", errno.EDQUOT: "disk quota exceeded",
            errno.EFBIG: "file too large for the file system or the process's file-size limit"}
"""The errno values of a full disk (or quota, or file-size limit), and how a message says them."""


def write_error(path: Path, exc: OSError, what: str = "") -> WriteError:
    """The user-facing error of a failed write of ``path`` (``what``: e.g. "the plot", for the message)."""
    shown = clip(str(path), 200)  # a path can be thousands of characters
    if exc.errno in NO_SPACE:
        return WriteError(f"{NO_SPACE[exc.errno]} writing {shown}")
    return WriteError(f"{shown}: cannot write{' ' + what if what else ''} ({exc.strerror or clip(str(exc), 200)})")


def check_output_folder(path: Path, option: str) -> None:
    """Refuse an output ``path`` whose folder does not exist (or is a file), before any work is done.

    The message is one line with both paths cut (a path can be thousands of characters) and names
    the command's option: ``--onnx <path>: the folder <folder> does not exist``.

    Args:
        path: the output file (its folder, ``.`` for a bare name, must exist).
        option: the option that gave ``path``, e.g. ``"--onnx"``.

    Raises:
        DroneraceError: the folder of ``path`` is not an existing folder.
    """
    folder = Path(path).parent
    if not folder.is_dir():
        raise DroneraceError(f"{option} {clip(str(path))}: the folder {clip(str(folder))} does not exist")


NAME_MAX = 255
"""The longest file name (one path component, in bytes) of the common file systems (ext4, xfs, btrfs, tmpfs)."""
_RANDOM = 8  # the characters tempfile.mkstemp puts between its prefix and suffix
_SUFFIX_MAX = 32  # a longer "suffix" (``a.<240 characters>``) is no format's: such a name is cut as a whole


def _cut(text: str, limit: int) -> str:
    """The longest start of ``text`` of at most ``limit`` bytes in the file system's encoding, cut
    between characters (never within a multi-byte UTF-8 one)."""
    text = text[:limit]  # no character is under one byte
    while len(os.fsencode(text)) > limit:
        text = text[:-1]
    return text


def _temp_affixes(name: str) -> tuple[str, str]:
    """The ``mkstemp`` prefix and suffix of a temporary file for the destination ``name``:
    ``.<name>.`` and ``.tmp<suffix>``, where a long name's stem is cut (its suffix kept) so that the
    whole temporary name is at most :data:`NAME_MAX` bytes."""
    suffix = Path(name).suffix
    if len(os.fsencode(suffix)) > _SUFFIX_MAX:
        suffix = ""
    stem = name[:len(name) - len(suffix)]
    tail = f".tmp{suffix}"
    # the bytes left for the stem: two dots around the name, the random part, the tail and the suffix in the name
    room = NAME_MAX - 2 - _RANDOM - len(os.fsencode(tail)) - len(os.fsencode(suffix))
    return f".{_cut(stem, room)}{suffix}.", tail


def temp_glob(pattern: str) -> str:
    """The glob of the temporary files :func:`atomic_path` makes for the destination names that match
    ``pattern`` (a literal name, or a short glob such as ``model_*.pt``), e.g. to delete the ones a
    ``kill -9`` left. A long literal name is cut as in its temporary names; a cut name keeps its
    suffix, so ``<start>*<suffix>`` matches the cut ones too. The end is ``.tmp*``: a temporary name
    without the suffix is matched as well."""
    prefix, _ = _temp_affixes(pattern)
    return f"{prefix}*.tmp*"


@contextmanager
def atomic_path(path: Path, what: str = "") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer a format from the name
    work) to write the whole file to; on a clean exit it is fsynced and renamed over ``path``. Its name
    is at most :data:`NAME_MAX` bytes, whatever the length of ``path``'s name; a ``path`` whose own name
    is longer fails at once.

    On any error the temporary file is removed and ``path`` is left as it was; an :class:`OSError`
    becomes a :class:`DroneraceError` naming ``path``.
    """
    path = Path(path)
    try:
        if len(os.fsencode(path.name)) > NAME_MAX:  # the rename would refuse it, after the whole write
            raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG), str(path))
        prefix, suffix = _temp_affixes(path.name)
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=suffix)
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


def write_atomic(path: Path, data: bytes | memoryview | str | Callable[[BinaryIO], None], what: str = "") -> Path:
    """Write ``data`` (bytes, text as UTF-8, or a function that writes to a binary file) to ``path``
    atomically (see :func:`atomic_path`). Returns ``path``."""
    with atomic_path(path, what) as tmp, open(tmp, "wb") as f:
        if callable(data):
            data(f)
        else:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)


def append_line(path: Path, line: str) -> None:
    """Append ``line`` (which ends with a newline) to ``path`` whole or not at all: a failed write
    (a full disk) is cut off again, so the file never holds half a line that a later append would
    glue to the next one.

    Raises:
        WriteError: the line could not be written.
    """
    data = memoryview(line.encode("utf-8"))
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    except OSError as exc:
        raise write_error(path, exc) from None
    try:
        start = os.fstat(fd).st_size
        try:
            while data:
                written = os.write(fd, data)
                if written <= 0:  # no progress: as full as a disk gets
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                data = data[written:]
        except OSError as exc:
            try:
                os.ftruncate(fd, start)
            except OSError:
                pass
            raise write_error(path, exc) from None
    finally:
        os.close(fd)
