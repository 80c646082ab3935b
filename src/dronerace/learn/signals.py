"""SIGINT and SIGTERM (Ctrl-C, a scheduler's stop) around code that a KeyboardInterrupt must not cut in two."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator, Sequence

import torch

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def held(deliver: bool) -> Iterator[None]:
    """Inside the block SIGINT and SIGTERM are noted instead of handled (main thread only; one that is
    ignored stays ignored). At its end the handlers from before come back and, with ``deliver`` and when
    the block raised nothing, each noted signal is raised again for them; without ``deliver`` it is
    dropped (the stop it asks for is already under way)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []

    def note(signum: int, frame: object) -> None:
        noted.append(signum)

    previous: dict[int, object] = {}
    with _blocked(_SIGNALS):  # one handled between two swaps would leave the other one swapped for good
        for sig in _SIGNALS:
            if signal.getsignal(sig) not in (None, signal.SIG_IGN):  # None: set outside Python, left alone
                previous[sig] = signal.signal(sig, note)
    try:
        yield
    finally:
        with _blocked(list(previous)):
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    for sig in dict.fromkeys(noted) if deliver else ():
        signal.raise_signal(sig)  # its handler runs before this call returns


@contextlib.contextmanager
def _blocked(signals: Sequence[int]) -> Iterator[None]:
    """``signals`` wait at the OS level inside the block (where it can: not on Windows), and are handled
    at its end by the handlers then in place. One that Python had already caught is handled on entry."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None or not signals:
        yield
        return
    mask = block(signal.SIG_BLOCK, [])  # the mask as it is; a handler that raises here changed nothing
    try:
        block(signal.SIG_BLOCK, signals)
        yield
    finally:
        block(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def device_scope(device: str | torch.device) -> Iterator[None]:
    """``with torch.device(device)``: tensors created inside are born on ``device``. A KeyboardInterrupt
    inside torch's push or pop of that function mode leaves its mode stack broken ("trying to pop from
    empty mode stack" instead of the interrupt), so the signals wait for the block's end."""
    with held(deliver=True), torch.device(device):
        yield
