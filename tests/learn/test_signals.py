"""SIGINT and SIGTERM held around code a KeyboardInterrupt must not cut in two (dronerace.learn.signals)."""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator

import pytest
import torch
import torch.overrides
import torch.utils._device

from dronerace.learn.signals import device_scope, held


@pytest.fixture
def ctrl_c() -> Iterator[None]:
    """A terminal's SIGINT handler and a Python SIGTERM handler that raises too, whatever was there."""
    def term(signum, frame):
        raise KeyboardInterrupt("SIGTERM")

    previous = {signal.SIGINT: signal.signal(signal.SIGINT, signal.default_int_handler),
                signal.SIGTERM: signal.signal(signal.SIGTERM, term)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _handlers() -> tuple[object, object]:
    return signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_is_handled_once_at_the_end(ctrl_c, sig: int) -> None:
    before, lines = _handlers(), []
    with pytest.raises(KeyboardInterrupt):
        with held(deliver=True):
            signal.raise_signal(sig)
            signal.raise_signal(sig)  # the same request twice: handled once
            lines.append("after")
    assert lines == ["after"] and _handlers() == before


def test_without_deliver_a_signal_is_dropped(ctrl_c) -> None:
    before = _handlers()
    with held(deliver=False):
        signal.raise_signal(signal.SIGINT)
        signal.raise_signal(signal.SIGTERM)
    assert _handlers() == before


def test_an_error_of_the_block_is_the_one_raised(ctrl_c) -> None:
    before = _handlers()
    with pytest.raises(ValueError, match="its own"):
        with held(deliver=True):
            signal.raise_signal(signal.SIGINT)
            raise ValueError("its own")
    assert _handlers() == before


def test_an_ignored_sigint_stays_ignored(ctrl_c) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with held(deliver=True):
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        signal.raise_signal(signal.SIGINT)
    assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN


class _SigintAtLine:
    """Sends SIGINT at the ``k``-th line executed in torch's device-mode code (push, pop, dispatch)."""

    FILES = {torch.utils._device.__file__, torch.overrides.__file__}

    def __init__(self, k: int) -> None:
        self.k, self.seen, self.where = k, 0, None

    def call(self, frame, event, arg):
        return self.line if frame.f_code.co_filename in self.FILES else None

    def line(self, frame, event, arg):
        if event == "line" and self.where is None:
            self.seen += 1
            if self.seen == self.k:
                self.where = f"{frame.f_code.co_name}:{frame.f_lineno}"
                signal.raise_signal(signal.SIGINT)  # to this thread: handled at the next line
        return self.line


def test_a_ctrl_c_anywhere_in_torch_s_device_mode_is_one_clean_interrupt(ctrl_c) -> None:
    """A SIGINT inside ``with torch.device(...)`` (torch's function-mode stack, popped and pushed around
    each call) ended in "RuntimeError: trying to pop from empty mode stack" instead of the interrupt
    (the interrupt fuzzer, 1 of 6,552 cases: a Ctrl-C while the model was built). Here it comes at each
    line of torch's mode code in turn; each time the block ends whole, then the interrupt is raised."""
    stack = torch._C._len_torch_function_stack()
    places = []
    for k in range(1, 1000):
        injector, built, interrupted = _SigintAtLine(k), [], False
        sys.settrace(injector.call)
        try:
            with device_scope("cpu"):
                built.append(torch.nn.Linear(2, 3).weight.device)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            sys.settrace(None)
        assert interrupted == (injector.where is not None)
        if injector.where is None:  # past the last line
            break
        places.append(injector.where)
        assert built == [torch.device("cpu")], injector.where
        assert torch._C._len_torch_function_stack() == stack, injector.where
    assert any(p.startswith("_pop_mode_temporarily") for p in places), places
