"""Property tests: invariants of the pure terms over random inputs."""

import torch
from env_factories import make_inputs
from hypothesis import given, settings
from hypothesis import strategies as st

from dronerace.env.config import ObsCfg, RewardCfg
from dronerace.env.gates import segment_crossings
from dronerace.env.observations import drone_state, waypoint_info
from dronerace.env.rewards import guidance
from dronerace.sim.frames import quat_normalize
from dronerace.world.waypoints import Waypoints

N = 64
SETTINGS = settings(max_examples=25, deadline=None)
seeds = st.integers(0, 2**31 - 1)


def rand(seed: int, *shape: int, scale: float = 1.0) -> torch.Tensor:
    return scale * torch.randn(*shape, generator=torch.Generator().manual_seed(seed))


@SETTINGS
@given(seeds)
def test_a_crossing_never_counts_backwards_and_lies_inside(seed):
    start, end = rand(seed, N, 1, 3, scale=2.0), rand(seed + 1, N, 1, 3, scale=2.0)
    quat = quat_normalize(rand(seed + 2, N, 1, 4))
    pos, size = torch.zeros(N, 1, 3), torch.full((N, 1), 1.5)
    fwd = segment_crossings(start, end, pos, quat, size, size)
    back = segment_crossings(end, start, pos, quat, size, size)
    assert not (fwd & back).any()
    wps = Waypoints(pos_w=pos, quat_w=quat, width=size, height=size, gate=torch.zeros(N, 1, dtype=torch.bool))
    normal = wps.normal_w()[:, 0]
    side_a = ((start[:, 0] - pos[:, 0]) * normal).sum(-1)
    side_b = ((end[:, 0] - pos[:, 0]) * normal).sum(-1)
    hit = fwd[:, 0, 0]
    assert (side_a[hit] <= 0).all() and (side_b[hit] > 0).all()


@SETTINGS
@given(seeds)
def test_observations_are_bounded_and_finite(seed):
    cfg = ObsCfg()
    quat = quat_normalize(rand(seed, N, 4))
    state = drone_state(rand(seed + 1, N, 3, scale=100.0), rand(seed + 2, N, 3), quat,
                        rand(seed + 3, N, 3, scale=50.0), rand(seed + 4, N, 3, scale=30.0), cfg)
    corners = rand(seed + 5, N, 4, 3, scale=30.0)
    info = waypoint_info(rand(seed + 6, N, 3, scale=30.0), quat, rand(seed + 7, N, 3, scale=30.0),
                         quat_normalize(rand(seed + 8, N, 4)), corners, cfg)
    for x in (state, info):
        assert torch.isfinite(x).all() and (x.abs() <= 1.0 + 1e-6).all()
    assert (info[:, 1:5] >= 0).all()


@SETTINGS
@given(seeds)
def test_guidance_is_bounded_and_zero_beyond_k0(seed):
    cfg = RewardCfg()
    pos_g = rand(seed, N, 3, scale=3.0)
    size = 1.4 + 0.6 * torch.rand(N, generator=torch.Generator().manual_seed(seed))
    r = guidance(make_inputs(n=N, target_pos_g=pos_g, target_width=size, target_height=size), cfg)
    assert torch.isfinite(r).all()
    assert (r <= 0).all() and (r >= -cfg.guidance_rejection).all()
    assert (r[pos_g[:, 0].abs() >= cfg.guidance_x_thresh] == 0).all()
