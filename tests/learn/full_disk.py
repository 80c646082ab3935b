"""A full disk for the writes of :mod:`dronerace.atomic` (checkpoints, config.yaml, meta.json,
progress lines, through :mod:`dronerace.learn.checkpoint` and the run log): writes beyond ``free`` bytes fail with ENOSPC, as a real full file system does
(the first write that does not fit writes what fits, the next one fails)."""

from __future__ import annotations

import builtins
import errno
import math
import os

import pytest


def _no_space() -> OSError:
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


class FullDisk:
    """Stands in for the ``os`` module and (:meth:`open_file`) ``open`` of :mod:`dronerace.atomic`; ``free`` bytes are left
    (``math.inf`` until a test fills the disk)."""

    def __init__(self) -> None:
        self.free = math.inf
        self.refused = 0

    def __getattr__(self, name: str):
        return getattr(os, name)

    def take(self, size: int) -> int:
        """How many of ``size`` bytes fit (and are taken); raises ENOSPC when none do."""
        n = int(min(size, self.free))
        if size and not n:
            self.refused += 1
            raise _no_space()
        self.free -= n
        return n

    def write(self, fd: int, data) -> int:
        return os.write(fd, bytes(data[:self.take(len(data))]))

    def fdopen(self, fd: int, mode: str = "r", *args, **kw):
        return _File(os.fdopen(fd, mode, *args, **kw), self)

    def open_file(self, file, mode: str = "r", *args, **kw):
        return _File(builtins.open(file, mode, *args, **kw), self)


class _File:
    def __init__(self, file, disk: FullDisk) -> None:
        self.file, self.disk = file, disk

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.file.close()

    def write(self, data) -> int:
        data = memoryview(data).cast("B")
        n = self.disk.take(len(data))
        self.file.write(data[:n])
        if n < len(data):
            self.file.flush()
            self.disk.refused += 1
            raise _no_space()
        return n

    def __getattr__(self, name: str):
        return getattr(self.file, name)


@pytest.fixture
def full_disk(monkeypatch: pytest.MonkeyPatch) -> FullDisk:
    """A :class:`FullDisk` under dronerace.atomic (its writes only; nothing else sees it)."""
    import dronerace.atomic as atomic

    disk = FullDisk()
    monkeypatch.setattr(atomic, "os", disk)
    monkeypatch.setattr(atomic, "open", disk.open_file, raising=False)
    return disk
