"""ONNX export: onnxruntime on the exported graph matches the PyTorch policy on recorded observations."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from dronerace.errors import DroneraceError
from dronerace.evaluate.policies import checkpoint_env_cfg, shipped_path
from dronerace.learn.export import export_onnx
from dronerace.learn.policy import load_policy

ort = pytest.importorskip("onnxruntime")
SHIPPED = shipped_path()


def _recorded_observations(checkpoint: Path, steps: int = 12, n: int = 8) -> list[dict]:
    """Observations the policy meets when it flies its own training env (depth, state, ...)."""
    from dronerace.env.racing_env import RacingEnv

    cfg = checkpoint_env_cfg(str(checkpoint))
    cfg.sim.compile = False
    env = RacingEnv(cfg, n, "cpu", seed=3)
    policy = load_policy(checkpoint)
    obs, recorded = env.get_observations(), []
    with torch.inference_mode():
        for _ in range(steps):
            recorded.append({k: obs[k].clone() for k in ("depth", "state", "waypoints", "last_action")})
            obs, *_ = env.step(policy(obs))
    env.close()
    return recorded


def test_onnx_matches_the_policy_on_recorded_observations(tmp_path: Path) -> None:
    graph, contract_path = export_onnx(SHIPPED, tmp_path / "shipped.onnx")
    contract = json.loads(contract_path.read_text())
    assert list(contract["inputs"]) == ["depth", "state", "waypoints", "last_action"]
    assert contract["inputs"]["depth"]["shape"] == ["batch", 1, 9, 16]
    assert contract["control_rate_hz"] == pytest.approx(25.0)
    assert contract["output"]["action"]["shape"] == ["batch", 4]
    session = ort.InferenceSession(str(graph), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == list(contract["inputs"])
    policy = load_policy(SHIPPED)
    worst = 0.0
    for obs in _recorded_observations(SHIPPED):
        from tensordict import TensorDict

        expected = policy(TensorDict(obs, batch_size=[obs["state"].shape[0]]))
        (got,) = session.run(["action"], {k: v.numpy() for k, v in obs.items()})
        worst = max(worst, float((torch.from_numpy(got) - expected).abs().max()))
    assert worst <= 1e-5
    assert float(expected.abs().max()) > 0.05  # the policy acts: the match is not between zeros


def test_bad_export_requests_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(DroneraceError, match="must end in .onnx"):
        export_onnx(SHIPPED, tmp_path / "policy.bin")
    out = tmp_path / "missing" / "p.onnx"
    with pytest.raises(DroneraceError, match=f"^--onnx {out}: the folder {out.parent} does not exist$"):
        export_onnx(SHIPPED, out)
    with pytest.raises(DroneraceError, match="checkpoint not found"):
        export_onnx(tmp_path / "nope.pt", tmp_path / "p.onnx")


@pytest.mark.parametrize("name", ["p.bin", "shipped.pt", "p.onnx.bak"])
def test_the_onnx_suffix_is_refused_before_the_checkpoint_is_read(name: str, tmp_path: Path) -> None:
    """Same rule as track show --out (which wrote a PNG over `--out shipped.pt`): a name that is no
    .onnx is refused first, whatever the checkpoint, and an existing file there is left alone; the
    suffix's case does not matter (it was `!= ".onnx"`)."""
    existing = tmp_path / name
    existing.write_bytes(b"a checkpoint")
    with pytest.raises(DroneraceError, match=f"^--onnx {existing}: the file name must end in .onnx "):
        export_onnx(tmp_path / "nope.pt", existing)
    assert existing.read_bytes() == b"a checkpoint"
    with pytest.raises(DroneraceError, match="checkpoint not found"):  # the name passed
        export_onnx(tmp_path / "nope.pt", tmp_path / "P.ONNX")

@pytest.mark.parametrize("name, message", [("p.onnx", r"\.\.\.: the folder .*\.\.\. does not exist$"),
                                           ("p.bin", r"\.\.\.: the file name must end in \.onnx \(export writes an ONNX graph\)$")])
def test_a_long_onnx_path_is_cut_in_the_message(name: str, message: str, tmp_path: Path, long_path: str) -> None:
    """Issue 36: the 3000-character path came back whole, twice for a missing folder."""
    with pytest.raises(DroneraceError, match=message) as exc:
        export_onnx(SHIPPED, tmp_path / long_path / name)
    assert len(str(exc.value)) < 450


def test_cli_exports_the_shipped_policy_by_name(tmp_path: Path, monkeypatch, capsys) -> None:
    from dronerace.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["export", "shipped", "--onnx", "shipped.onnx"]) == 0
    assert (tmp_path / "shipped.onnx").is_file()
    assert json.loads((tmp_path / "shipped.json").read_text())["checkpoint"] == "shipped.pt"


def test_cli_exports_a_stage_of_the_shipped_chain(tmp_path: Path, monkeypatch, capsys) -> None:
    from dronerace.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["export", "shipped:depth", "--onnx", "depth.onnx"]) == 0
    assert json.loads((tmp_path / "depth.json").read_text())["checkpoint"] == "depth.pt"
