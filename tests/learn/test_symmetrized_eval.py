"""scripts/symmetrized_eval.py: the deploy-time symmetrized policy is mirror-equivariant, its
``mirror`` mode is the mirror image of the policy, and its one-sided modes latch the side per segment."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import torch
from tensordict import TensorDict
from torch.testing import assert_close

from dronerace.learn.symmetry import ObservationMirror, action_mirror

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "symmetrized_eval.py"


def _script():
    spec = importlib.util.spec_from_file_location("symmetrized_eval", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _obs(gen: torch.Generator, n: int = 5) -> TensorDict:
    return TensorDict({"state": torch.randn(n, 18, generator=gen), "waypoints": torch.randn(n, 34, generator=gen),
                       "last_action": torch.randn(n, 4, generator=gen),
                       "depth": torch.rand(n, 1, 3, 4, generator=gen)}, batch_size=[n])


def _mirror(obs: TensorDict) -> TensorDict:
    mirrored = ObservationMirror(["state", "waypoints", "last_action"], None).observations(obs)
    mirrored["depth"] = obs["depth"].flip(-1)
    return mirrored


class _Linear:
    """A one-sided toy policy: a fixed random linear map of every group."""

    def __init__(self, gen: torch.Generator) -> None:
        self.weight = torch.randn(18 + 34 + 4 + 12, 4, generator=gen)

    def __call__(self, obs: TensorDict) -> torch.Tensor:
        x = torch.cat([obs["state"], obs["waypoints"], obs["last_action"], obs["depth"].flatten(1)], -1)
        return x @ self.weight


def test_symmetrized_policy_is_mirror_equivariant_and_mirror_mode_is_the_image():
    gen = torch.Generator().manual_seed(0)
    f, obs, module = _Linear(gen), _obs(gen), _script()
    sym = module.Symmetrized(f, average=True)
    assert_close(sym(_mirror(obs)), action_mirror()(sym(obs)))  # pi(M o) = A pi(o)
    assert not torch.allclose(f(_mirror(obs)), action_mirror()(f(obs)))  # f itself is not: the test can fail
    image = module.Symmetrized(f, average=False)
    assert_close(image(obs), action_mirror()(f(_mirror(obs))))
    assert_close(sym(obs), 0.5 * (f(obs) + image(obs)))


def _segment_obs(gen: torch.Generator, first: list[float], second: list[float]) -> TensorDict:
    """One env's observation whose next two gates are centred at ``first`` and ``second`` (body
    frame, units of 20 m): every corner at the centre's distance and direction."""
    obs = _obs(gen, n=1)
    blocks = []
    for centre in (torch.tensor(first), torch.tensor(second)):
        dist = centre.norm()
        blocks.append(torch.cat([torch.ones(1), dist.repeat(4), (centre / dist).repeat(4)]))
    obs["waypoints"] = torch.cat(blocks).unsqueeze(0)
    return obs


def test_one_sided_policy_mirrors_the_other_side_and_latches_it_per_segment():
    gen = torch.Generator().manual_seed(1)
    f, module = _Linear(gen), _script()
    centres = module.gate_centres(_segment_obs(gen, [0.2, 0.0, 0.0], [0.3, 0.1, 0.0])["waypoints"])
    assert_close(centres, torch.tensor([[[0.2, 0.0, 0.0], [0.3, 0.1, 0.0]]]))
    left, right = module.Canonical(f, left=True), module.Canonical(f, left=False)
    image = lambda o: action_mirror()(f(_mirror(o)))  # noqa: E731
    turn_left = _segment_obs(gen, [0.2, 0.0, 0.0], [0.3, 0.1, 0.0])
    assert_close(left(turn_left), f(turn_left))
    assert_close(right(turn_left), image(turn_left))
    # the same segment, the drone yawed so that the second gate now lies right of the first: kept
    same = _segment_obs(gen, [0.19, 0.01, 0.0], [0.3, -0.02, 0.0])
    assert_close(left(same), f(same))
    assert_close(right(same), image(same))
    # the first gate passed: the old second gate is the next one, the turn after it goes right
    passed = _segment_obs(gen, [0.28, -0.02, 0.0], [0.4, -0.2, 0.0])
    assert_close(left(passed), image(passed))
    assert_close(right(passed), f(passed))


def test_a_missing_checkpoint_is_a_message_not_a_traceback(tmp_path):
    out = subprocess.run([sys.executable, str(SCRIPT), "sym", "hard", str(tmp_path / "none.pt"), str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode != 0
    assert "symmetrized_eval: policy checkpoint" in out.stderr and "not found" in out.stderr
    assert "Traceback" not in out.stderr
