"""Termination reasons: substep order decides, exactly one reason per ended episode."""

import torch

from dronerace.env.terminations import ENDINGS, Termination, first_substep, is_crash, resolve, valid_segments

S = 10


def test_first_substep_and_valid_segments():
    flags = torch.zeros(3, S, dtype=torch.bool)
    flags[0, 4] = flags[0, 7] = True
    flags[1, 0] = True
    first = first_substep(flags)
    assert first.tolist() == [4, 0, S]
    valid = valid_segments(first, S)
    assert valid.sum(1).tolist() == [4, 0, S]


def run(coll=S, oob=S, invalid=False, finished=False, steps=1, max_steps=150) -> Termination:
    code = resolve(torch.tensor([coll]), torch.tensor([oob]), torch.tensor([invalid]), torch.tensor([finished]),
                   torch.tensor([steps]), max_steps, S)
    return Termination(int(code[0]))


def test_each_reason_alone():
    assert run() is Termination.RUNNING
    assert run(coll=3) is Termination.COLLISION
    assert run(oob=9) is Termination.OUT_OF_BOUNDS
    assert run(finished=True) is Termination.FINISH
    assert run(steps=150) is Termination.TIMEOUT
    assert run(steps=149) is Termination.RUNNING
    assert run(invalid=True) is Termination.INVALID_ACTION


def test_reasons_are_exclusive_and_ordered():
    assert run(coll=5, oob=2, steps=150) is Termination.OUT_OF_BOUNDS
    assert run(coll=2, oob=5) is Termination.COLLISION
    assert run(coll=2, oob=2) is Termination.COLLISION  # a contact wins a tie with the walls
    # a finish (its crossing was before the crash substep) wins over the later contact
    assert run(coll=6, finished=True, steps=150) is Termination.FINISH
    assert run(coll=3, steps=150) is Termination.COLLISION
    assert run(coll=3, invalid=True, finished=True) is Termination.INVALID_ACTION


def test_crashes_and_endings():
    code = torch.tensor([int(t) for t in Termination])
    assert is_crash(code).tolist() == [t in (Termination.COLLISION, Termination.OUT_OF_BOUNDS) for t in Termination]
    assert Termination.RUNNING not in ENDINGS and len(ENDINGS) == len(Termination) - 1
