"""Termination reasons: substep order decides, exactly one reason per ended episode."""

import torch

from dronerace.env.terminations import first_substep, resolve, valid_segments

S = 10


def test_first_substep_and_valid_segments():
    flags = torch.zeros(3, S, dtype=torch.bool)
    flags[0, 4] = flags[0, 7] = True
    flags[1, 0] = True
    first = first_substep(flags)
    assert first.tolist() == [4, 0, S]
    valid = valid_segments(first, S)
    assert valid.sum(1).tolist() == [4, 0, S]


def run(coll=S, oob=S, invalid=False, finished=False, steps=1, max_steps=150):
    t = resolve(torch.tensor([coll]), torch.tensor([oob]), torch.tensor([invalid]), torch.tensor([finished]),
                torch.tensor([steps]), max_steps, S)
    return {k: bool(v[0]) for k, v in t.as_dict().items()}, t


def test_each_reason_alone():
    assert run()[0] == dict.fromkeys(["collision", "out_of_bounds", "invalid_action", "finish", "timeout"], False)
    assert run(coll=3)[0]["collision"]
    assert run(oob=9)[0]["out_of_bounds"]
    assert run(finished=True)[0]["finish"]
    assert run(steps=150)[0]["timeout"]
    assert not run(steps=149)[0]["timeout"]
    assert run(invalid=True)[0]["invalid_action"]


def test_reasons_are_exclusive_and_ordered():
    flags, t = run(coll=5, oob=2, steps=150)
    assert flags["out_of_bounds"] and not flags["collision"] and not flags["timeout"]
    assert bool(t.crashed[0]) and bool(t.done[0])
    flags, _ = run(coll=2, oob=5)
    assert flags["collision"] and not flags["out_of_bounds"]
    # a finish (its crossing was before the crash substep) wins over the later contact
    flags, _ = run(coll=6, finished=True, steps=150)
    assert flags["finish"] and not flags["collision"] and not flags["timeout"]
    flags, _ = run(coll=3, steps=150)
    assert flags["collision"] and not flags["timeout"]
    flags, _ = run(coll=3, invalid=True, finished=True)
    assert sum(flags.values()) == 1 and flags["invalid_action"]
