"""Atomic output files: write to a temporary file in the same folder, flush it to disk, rename it over
the target (``os.replace``). A full disk, a crash or ``kill -9`` therefore leaves either the previous
file or the complete new one, never a truncated one; a failed write is a :class:`WriteError`
that names the file ("no space left on device writing X"). A temporary file is named
``.<name>.<random>.tmp<suffix>`` (the suffix kept for writers that infer a format from it; a long
name's stem is cut so that the temporary name fits the destination file system's limit,
:func:`name_max`), so a caller can find the ones a ``kill -9`` left with :func:`temp_glob`
(``learn.checkpoint.remove_partial_saves``).
:func:`check_output_folder` is the check an output option makes before any work: its folder exists;
:func:`check_suffix` the one of an option whose file format the command fixes (``--out x.png``).
"""

from __future__ import annotations

import errno
import os
import secrets
import string
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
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


def check_suffix(path: Path | str, suffixes: tuple[str, ...], option: str, what: str) -> None:
    """Refuse an output ``path`` whose suffix (case-insensitive) is none of ``suffixes``, before any
    work is done: the command writes one format whatever the name, so ``--out policy.pt`` would
    overwrite a checkpoint with an image. One line, the path cut:
    ``--out <path>: the file name must end in .png (track show writes a PNG image)``.

    Args:
        path: the output file.
        suffixes: the accepted suffixes, lower case with their dot, e.g. ``(".mp4", ".gif")``.
        option: the option that gave ``path``, e.g. ``"--out"``.
        what: what the command writes there, e.g. ``"track show writes a PNG image"``.

    Raises:
        DroneraceError: the suffix of ``path`` is not one of ``suffixes``.
    """
    if Path(path).suffix.lower() not in suffixes:
        raise DroneraceError(f"{option} {clip(str(path))}: the file name must end in {' or '.join(suffixes)} "
                             f"({what})")


NAME_MAX = 255
"""The longest file name (one path component, in bytes) of the common file systems (ext4, xfs, btrfs,
tmpfs): :func:`name_max` where the file system cannot be asked."""
_RANDOM = 8  # the random characters between a temporary name's prefix and suffix (as tempfile's)
_ALPHABET = string.ascii_lowercase + string.digits + "_"
_SUFFIX_MAX = 32  # a longer "suffix" (``a.<240 characters>``) is no format's: such a name is cut as a whole


def name_max(folder: Path) -> int:
    """The longest file name (one path component, in bytes) in ``folder``: its file system's
    ``PC_NAME_MAX`` (e.g. 143 for eCryptfs, 255 for ext4), or :data:`NAME_MAX` where the platform has
    no ``os.pathconf`` (Windows), the folder is missing or the file system sets no limit."""
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return NAME_MAX
    return limit if limit > 0 else NAME_MAX  # -1: no limit, and 255 is safe everywhere


def _cut(text: str, limit: int) -> str:
    """The longest start of ``text`` of at most ``limit`` bytes in the file system's encoding, cut
    between characters (never within a multi-byte UTF-8 one)."""
    text = text[:limit]  # no character is under one byte
    while len(os.fsencode(text)) > limit:
        text = text[:-1]
    return text


def _temp_affixes(name: str, limit: int) -> tuple[str, str]:
    """The prefix and suffix of a temporary file for the destination ``name``:
    ``.<name>.`` and ``.tmp<suffix>``, where a long name's stem is cut (its suffix kept) so that the
    whole temporary name is at most ``limit`` bytes (:func:`name_max`)."""
    suffix = Path(name).suffix
    fixed = 2 + _RANDOM + len(".tmp")  # the two dots around the name, the random part, ".tmp"
    # the suffix appears twice (name and tail); POSIX allows no limit under 14 bytes, so room >= 0
    if len(os.fsencode(suffix)) > min(_SUFFIX_MAX, (limit - fixed) // 2):  # no format's, or no room for it twice
        suffix = ""
    stem = name[:len(name) - len(suffix)]
    room = limit - fixed - 2 * len(os.fsencode(suffix))  # the bytes left for the stem
    return f".{_cut(stem, room)}{suffix}.", f".tmp{suffix}"


def temp_glob(pattern: str, folder: Path) -> str:
    """The glob of the temporary files :func:`atomic_path` makes in ``folder`` for the destination
    names that match ``pattern`` (a literal name, or a short glob such as ``model_*.pt``), e.g. to
    delete the ones a ``kill -9`` left. A long literal name is cut as in its temporary names (to
    ``folder``'s limit); a cut name keeps its suffix, so ``<start>*<suffix>`` matches the cut ones
    too. The end is ``.tmp*``: a temporary name without the suffix is matched as well."""
    prefix, _ = _temp_affixes(pattern, name_max(folder))
    return f"{prefix}*.tmp*"


@contextmanager
def temp_beside(path: Path) -> Iterator[Path]:
    """A new empty file (mode 0600) beside ``path`` under a temporary name, ``.<name>.<random>.tmp<suffix>``
    (cut to the folder's limit, :func:`name_max`, bytes; found by :func:`temp_glob`), removed when the
    block ends however it ends (nothing to remove once the block renamed it away). The name is the
    caller's before the file exists, so a Ctrl-C at any point leaves no file behind (``mkstemp``
    makes the file first and hands its name over after: an interrupt in between left it).

    Raises:
        OSError: ``path``'s own name is over the limit (ENAMETOOLONG: a rename onto it would fail
            only after the whole write), or the folder takes no new file.
    """
    limit = name_max(path.parent)
    if len(os.fsencode(path.name)) > limit:
        raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG), str(path))
    prefix, suffix = _temp_affixes(path.name, limit)
    tmp = None
    try:
        while tmp is None:
            tmp = path.parent / f"{prefix}{''.join(secrets.choice(_ALPHABET) for _ in range(_RANDOM))}{suffix}"
            try:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            except FileExistsError:  # another writer's file, never ours to remove
                tmp = None
        yield tmp
    finally:
        if tmp is not None:
            with suppress(OSError):  # the error that ended the block is the one to report
                tmp.unlink(missing_ok=True)


@contextmanager
def atomic_path(path: Path, what: str = "") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that infer a format from the name
    work; :func:`temp_beside`) to write the whole file to; on a clean exit it is fsynced and renamed over
    ``path``. Its name fits the folder's limit (:func:`name_max`, bytes), whatever the length of
    ``path``'s name; a ``path`` whose own name is longer fails at once.

    On any error or interrupt the temporary file is removed and ``path`` is left as it was; an
    :class:`OSError` becomes a :class:`DroneraceError` naming ``path``.
    """
    path = Path(path)
    try:
        with temp_beside(path) as tmp:
            yield tmp
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.chmod(tmp, 0o644)  # the temporary file is 0600; outputs are ordinary readable files
            os.replace(tmp, path)
    except OSError as exc:
        raise write_error(path, exc, what) from None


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
