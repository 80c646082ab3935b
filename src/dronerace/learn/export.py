"""Export a trained policy for a flight stack: ONNX graph (encoder + network) and a contract file.

The graph takes the observation groups as separate inputs (``depth`` when the policy has a camera,
then ``state``, ``waypoints``, ``last_action``, each with a free batch dimension) and returns
``action`` (B, 4): the deterministic AETR command, the mean of the trained Gaussian policy, before
the env's clip to [-1, 1]. The contract (``<out>.json``) states everything the inputs and the
output assume: names, shapes, normalizations, frames, the AETR order, the rate controller's
curves and the control rate.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import torch
from torch import Tensor, nn

from dronerace.atomic import atomic_path, check_output_folder, write_atomic
from dronerace.cfg import clip
from dronerace.env.config import EnvCfg
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import check_finite_weights, checkpoint_env, load_checkpoint
from dronerace.learn.depth_features import FlatDepth
from dronerace.learn.encoded_env import DEPTH, LATENT, feature_resolution
from dronerace.learn.policy import Policy, policy_from_state

INPUTS = ("state", "waypoints", "last_action")
"""The vector inputs, in graph order (``depth`` comes first when present)."""
OPSET = 17


class ExportedPolicy(nn.Module):
    """The :class:`Policy` of a checkpoint with one tensor input per observation group."""

    def __init__(self, policy: Policy) -> None:
        super().__init__()
        self.mlp = policy.actor.mlp
        self.encoder = policy.encoder
        self.groups = policy.groups

    def forward(self, *inputs: Tensor) -> Tensor:
        """inputs: (depth,) + the :data:`INPUTS` tensors in order. Returns (B, 4) actions."""
        named = dict(zip(((DEPTH,) if self.encoder is not None else ()) + INPUTS, inputs))
        if self.encoder is not None:
            depth = named.pop(DEPTH)
            named[LATENT] = self.encoder(depth) if isinstance(self.encoder, FlatDepth) else self.encoder(depth)[0]
        return self.mlp(torch.cat([named[g] for g in self.groups], dim=-1))


def export_onnx(checkpoint: Path, out: Path) -> tuple[Path, Path]:
    """Write ``out`` (ONNX) and ``out`` with suffix ``.json`` (the contract). Returns both paths.

    Raises:
        DroneraceError: unreadable or unsafe checkpoint, weights holding NaN or inf, missing ``onnx``
            package, or an unwritable output (a full disk: "no space left on device writing OUT"; the
            writes are atomic, so no partial file is left).
    """
    checkpoint, out = Path(checkpoint), Path(out)
    state = load_checkpoint(checkpoint)
    policy = policy_from_state(state, str(checkpoint))
    check_finite_weights(policy, str(checkpoint))  # a diverged run, as eval refuses it (its std too)
    try:
        import onnx  # noqa: F401  (optional: pip install -e ".[export]")
    except ImportError:
        raise DroneraceError('export needs the onnx package: pip install -e ".[export]"') from None
    env = checkpoint_env(state, str(checkpoint))
    model = ExportedPolicy(policy).eval()
    examples = example_inputs(policy, state["obs_dims"])
    names = list(examples)
    if out.suffix != ".onnx":
        raise DroneraceError(f"--onnx {clip(str(out))}: the file name must end in .onnx")
    check_output_folder(out, "--onnx")
    contract_path = out.with_suffix(".json")
    # the graph goes to a temporary file, renamed into place once it and the contract are complete:
    # a full disk leaves no partial .onnx (the contract is renamed into place just before the graph)
    with atomic_path(out, "the ONNX graph") as graph_tmp:
        torch.onnx.export(model, tuple(examples.values()), str(graph_tmp), input_names=names,
                          output_names=["action"], dynamic_axes={n: {0: "batch"} for n in [*names, "action"]},
                          opset_version=OPSET, dynamo=False)
        write_atomic(contract_path, json.dumps(contract(checkpoint, env, examples, policy), indent=2) + "\n",
                     "the contract")
    return out, contract_path


def example_inputs(policy: Policy, obs_dims: dict[str, int]) -> dict[str, Tensor]:
    """One zero observation per graph input, batch 1, in graph order."""
    inputs = {}
    if policy.encoder is not None:
        inputs[DEPTH] = torch.zeros(1, 1, *feature_resolution(policy.encoder))
    for name in INPUTS:
        inputs[name] = torch.zeros(1, obs_dims[name])
    return inputs


def contract(checkpoint: Path, env: EnvCfg, inputs: dict[str, Tensor], policy: Policy) -> dict:
    """What the graph's inputs and output mean (units, frames, normalization) and what the actions drive."""
    o, cam, sim = env.obs, env.camera, env.sim
    ctl = sim.controller
    shapes = {k: ["batch", *v.shape[1:]] for k, v in inputs.items()}
    described = {
        DEPTH: (f"planar depth of the tilted camera / max_depth ({cam.max_depth:g} m), clipped to [0, 1] (1 = nothing "
                f"within max_depth); rows top to bottom, columns left to right; rendered at {cam.supersample}x and "
                "min-pooled (each pixel = the nearest of its sub-pixels)"),
        "state": (f"position relative to the spawn / {o.pos_max:g} m (3, world frame: x, y horizontal, z up), body x, y, z axes in world (9), "
                  f"world velocity / {o.vel_max:g} m/s (3), body rates / {o.ang_vel_max:g} rad/s (3, body FLU); "
                  "every entry clamped to [-1, 1]"),
        "waypoints": (f"for the next two gates (17 each): alignment cosine, 4 corner distances / {o.corner_dist_max:g} m, "
                      "4 unit vectors to the corners in the body frame (FLU); corner order (+y,+z), (-y,+z), (-y,-z), "
                      "(+y,-z) in the gate frame"),
        "last_action": "the previous action as the env applied it (AETR, clipped to [-1, 1]; zeros before the first)",
    }
    return {
        "checkpoint": checkpoint.name,
        "inputs": {k: {"shape": shapes[k], "dtype": "float32", "meaning": described[k]} for k in inputs},
        "output": {"action": {"shape": ["batch", 4], "dtype": "float32",
                              "meaning": "AETR: aileron (roll rate), elevator (pitch rate), throttle, rudder (yaw "
                                         "rate); clip to [-1, 1] before use (the policy mean may exceed it)"}},
        "control_rate_hz": 1.0 / sim.step_dt,
        "rate_controller": {"frame": "body FRD (roll, pitch, yaw), Betaflight-style",
                            "center_rate_dps": list(ctl.center_rate_dps), "max_rate_dps": list(ctl.max_rate_dps),
                            "expo": list(ctl.expo), "throttle": "stick -1..1 -> (T + 1) / 2 (docs/simulator.md)",
                            "physics_rate_hz": 1.0 / sim.dt},
        "camera": {"width": cam.width, "height": cam.height, "hfov_deg": cam.hfov_deg, "max_depth_m": cam.max_depth,
                   "tilt_deg": cam.tilt_deg, "tilt_range_deg": cam.tilt_range_deg, "mount_pos_b_m": list(cam.mount_pos_b),
                   "supersample": cam.supersample, "frame": "FLU, optical axis = x"} if DEPTH in inputs else None,
        "observation_cfg": asdict(o),
        "groups_order": policy.groups,
    }
