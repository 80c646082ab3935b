"""Domain randomization of the worlds: new tracks and obstacles per env (paper §III-C).

Segment mode draws a random 4-waypoint segment with obstacles for every env (``world.random_world``);
track mode loads the same track file into every env and appends the gate-less dummy waypoint.
"""

from __future__ import annotations

import torch

from dronerace.env.config import EnvCfg, Mode
from dronerace.world.kind_config import SegmentKind
from dronerace.world.levels import random_world
from dronerace.world.tracks import TrackSpec, load_track
from dronerace.world.world import World


def new_worlds(cfg: EnvCfg, num_envs: int, generator: torch.Generator, device: torch.device) -> World:
    """Worlds for ``num_envs`` envs per ``cfg.episode.mode``, drawn with ``generator``."""
    match cfg.episode.mode:
        case Mode.SEGMENT:
            return random_world(cfg.world, num_envs, generator, device)
        case Mode.TRACK:
            return track_world(cfg, num_envs, device)


def drawn_kinds(cfg: EnvCfg) -> tuple[SegmentKind, ...]:
    """The segment kinds the worlds of ``cfg`` draw with a share above 0, ``PAPER`` first where the
    shares leave it some; () with every share 0 or in track mode (then every world is ``PAPER``)."""
    shares = cfg.world.generator.kinds.shares()
    if cfg.episode.mode is not Mode.SEGMENT or not any(shares):
        return ()
    paper = (SegmentKind.PAPER,) if 1.0 - sum(shares) > 1e-9 else ()  # the shares' own check allows 1 + 1e-9
    return paper + tuple(SegmentKind(k) for k, share in enumerate(shares, 1) if share > 0)


def flown_track(cfg: EnvCfg) -> TrackSpec:
    """The track file of ``cfg.episode.track`` with the obstacles the episode keeps (all, some or none)."""
    spec = load_track(cfg.episode.track)
    if cfg.episode.only_obstacles is not None:
        spec = spec.only_obstacles(cfg.episode.only_obstacles)
    if not cfg.episode.obstacles:
        spec = spec.only_obstacles(())
    return spec


def flown_world(cfg: EnvCfg, num_envs: int, device: torch.device | str) -> World:
    """:func:`flown_track` in ``num_envs`` envs, mirrored with ``cfg.episode.mirror``."""
    world = flown_track(cfg).to_world(num_envs, device)
    return world.mirrored() if cfg.episode.mirror else world


def track_world(cfg: EnvCfg, num_envs: int, device: torch.device) -> World:
    """The track file of ``cfg.episode.track`` in every env, plus the dummy waypoint (original §14.1)."""
    world = flown_world(cfg, num_envs, device)
    radius = world.obstacle_free_radius
    world.waypoints = world.waypoints.append_dummy(cfg.episode.append_dummy_dist)
    world.obstacle_free_radius = torch.cat((radius, radius[:, -1:]), dim=1)
    return world
