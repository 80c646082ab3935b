"""``RacingEnv.keep``: dropping envs mid-rollout leaves the kept envs' flights bit for bit unchanged."""

import pytest
import torch

from dronerace.env.config import load_env_cfg
from dronerace.env.racing_env import RacingEnv
from dronerace.env.scripted import ScriptedPolicy
from dronerace.errors import DroneraceError

N = 6
KEEP = torch.tensor([1, 3, 4])


def _env(preset: str) -> RacingEnv:
    return RacingEnv(load_env_cfg(preset, ["world.obstacles.num_trees=6"]), N, "cpu", seed=4)


@pytest.mark.parametrize("preset", ["state", "depth"])
def test_kept_envs_fly_as_in_the_full_batch_until_a_respawn(preset: str) -> None:
    # until some env re-spawns (its spawn draws from the shared generator), the kept envs' steps
    # (physics, collisions, waypoints, rewards, observations, depth) are those of the full batch
    full, part = _env(preset), _env(preset)
    act_full, act_part = ScriptedPolicy(full), ScriptedPolicy(part)
    for _ in range(3):
        full.step(act_full(full.get_observations()))
        part.step(act_part(part.get_observations()))
    part.keep(KEEP)
    assert part.num_envs == 3 and part.world.num_envs == 3 and part.episode_length_buf.tolist() == [3, 3, 3]
    assert part.quad.state.pos_w.stride() == (1, 3)  # the column-major state layout is kept
    for name in full.get_observations().keys():
        assert torch.equal(part.get_observations()[name], full.get_observations()[name][KEEP])
    for _ in range(40):
        obs_f, rew_f, done_f, ex_f = full.step(act_full(full.get_observations()))
        obs_p, rew_p, done_p, ex_p = part.step(act_part(part.get_observations()))
        assert torch.equal(ex_p["step"].trace.pos_w, ex_f["step"].trace.pos_w[KEEP])
        assert torch.equal(rew_p, rew_f[KEEP]) and torch.equal(done_p, done_f[KEEP])
        if bool(done_f.any()):
            break
        for name in obs_f.keys():
            assert torch.equal(obs_p[name], obs_f[name][KEEP])
    part.close()
    full.close()


def test_keep_refuses_bad_ids() -> None:
    env = _env("state")
    with pytest.raises(DroneraceError, match="at least one"):
        env.keep(torch.tensor([], dtype=torch.long))
    with pytest.raises(DroneraceError, match="must lie in"):
        env.keep(torch.tensor([N]))
    with pytest.raises(DroneraceError, match="repeat"):
        env.keep(torch.tensor([1, 1]))
