"""Export a trained policy for a flight stack: ONNX graph (encoder + network) and a contract file.

The graph takes the observation groups as separate inputs (``depth`` when the policy has a camera,
then ``state``, ``waypoints``, ``last_action``, each with a free batch dimension) and returns
``action`` (B, 4): the deterministic AETR command, the mean of the trained Gaussian policy, before
the env's clip to [-1, 1]. The contract (``<out>.json``) states everything the inputs and the
output assume: names, shapes, normalizations, frames, the AETR order, the rate controller's
curves and the control rate; its ``graph_sha256`` is the graph's, so a reader can tell the two
files belong together.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import asdict
from pathlib import Path

import torch
from torch import Tensor, nn

from dronerace.atomic import atomic_path, check_output_folder, check_suffix, temp_beside, write_error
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
    """Write ``out`` (ONNX) and ``out`` with suffix ``.json`` (the contract, holding the graph's
    sha256). Returns both paths.

    Raises:
        DroneraceError: an ``out`` not ending in ``.onnx`` or in a missing folder (both before the
            checkpoint is read), unreadable or unsafe checkpoint, weights holding NaN or inf, missing ``onnx``
            package, or an unwritable output (a full disk: "no space left on device writing OUT"; the
            writes are atomic and the pair is replaced whole or not at all, so no partial file and no
            new graph beside an old contract is left).
    """
    checkpoint, out = Path(checkpoint), Path(out)
    check_suffix(out, (".onnx",), "--onnx", "export writes an ONNX graph")  # before the checkpoint is read
    check_output_folder(out, "--onnx")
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
    contract_path = out.with_suffix(".json")
    # both files are written to temporaries; the graph is renamed into place first, the contract last
    # (it names the graph's sha256: the pair is complete once it is in place), and a failure or Ctrl-C
    # at the contract puts the previous graph back, so the folder holds the old pair or the new one
    # (a kill -9 between the renames can still pair the new graph with the old contract: the sha256 tells)
    with _restored_on_error(out, "the ONNX graph"), atomic_path(contract_path, "the contract") as contract_tmp:
        with atomic_path(out, "the ONNX graph") as graph_tmp:
            torch.onnx.export(model, tuple(examples.values()), str(graph_tmp), input_names=names,
                              output_names=["action"], dynamic_axes={n: {0: "batch"} for n in [*names, "action"]},
                              opset_version=OPSET, dynamo=False)
            digest = hashlib.sha256(graph_tmp.read_bytes()).hexdigest()
            try:  # written before the graph is renamed; named in the error (not the graph this block names)
                contract_tmp.write_text(json.dumps(contract(checkpoint, env, examples, policy, digest), indent=2)
                                        + "\n", encoding="utf-8")
            except OSError as exc:
                raise write_error(contract_path, exc, "the contract") from None
    return out, contract_path


@contextmanager
def _restored_on_error(path: Path, what: str) -> Iterator[None]:
    """Put the file at ``path`` back as it was on entry (content and mode) if the block raises, an
    error or Ctrl-C; no file on entry: remove the one the block made. The previous file is copied to
    a temporary beside ``path`` (removed on exit) that one rename puts back whole."""
    with ExitStack() as temporary:  # the copy's temporary file, removed on exit however the block ends
        previous = None
        if path.is_file():
            try:
                previous = temporary.enter_context(temp_beside(path))
                shutil.copy2(path, previous)
            except OSError as exc:
                raise write_error(path, exc, what) from None
        try:
            yield
        except BaseException:
            try:
                if previous is None:
                    path.unlink(missing_ok=True)
                else:
                    with open(previous, "rb+") as f:
                        os.fsync(f.fileno())
                    os.replace(previous, path)
            except OSError:
                pass  # the first error is the one to report; the contract's sha256 still tells the graph apart
            raise


def example_inputs(policy: Policy, obs_dims: dict[str, int]) -> dict[str, Tensor]:
    """One zero observation per graph input, batch 1, in graph order."""
    inputs = {}
    if policy.encoder is not None:
        inputs[DEPTH] = torch.zeros(1, 1, *feature_resolution(policy.encoder))
    for name in INPUTS:
        inputs[name] = torch.zeros(1, obs_dims[name])
    return inputs


def contract(checkpoint: Path, env: EnvCfg, inputs: dict[str, Tensor], policy: Policy, graph_sha256: str) -> dict:
    """What the graph's inputs and output mean (units, frames, normalization) and what the actions
    drive; ``graph_sha256``: the graph file's SHA-256 (64 hex digits), which ties the contract to it."""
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
        "graph_sha256": graph_sha256,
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
