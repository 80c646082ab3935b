"""DCE: exact architecture (parameter counts, shapes), scaled variants, weight loading."""

from __future__ import annotations

import pytest
import torch

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.encoder import (
    VAE,
    dce_layout,
    load_aerial_gym_weights,
    load_dce,
    resolve_encoder,
    save_dce,
    shipped_encoders,
)


def _count(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


@pytest.fixture(scope="module")
def paper_vae() -> VAE:
    return VAE(270, 480)


def test_paper_parameter_counts(paper_vae: VAE) -> None:
    # aerial-gym-dce.md §2.1: encoder 2,123,840, decoder 9,342,833
    assert _count(paper_vae.encoder) == 2_123_840
    assert _count(paper_vae.img_decoder) == 9_342_833


def test_paper_layer_table(paper_vae: VAE) -> None:
    enc = paper_vae.encoder
    per_layer = {name: _count(getattr(enc, name)) for name in
                 ("conv0", "conv0_1", "conv1_0", "conv1_1", "conv0_jump_2", "conv2_0", "conv2_1",
                  "conv1_jump_3", "conv3_0", "dense0", "dense1")}
    assert per_layer == {"conv0": 832, "conv0_1": 9_248, "conv1_0": 25_632, "conv1_1": 18_496,
                         "conv0_jump_2": 32_832, "conv2_0": 102_464, "conv2_1": 73_856,
                         "conv1_jump_3": 204_928, "conv3_0": 409_728, "dense0": 1_180_160, "dense1": 65_664}
    layout = enc.layout
    assert layout.bottleneck_hw == (9, 15) and layout.flat_dim == 2304


def test_paper_shapes(paper_vae: VAE) -> None:
    with torch.no_grad():
        logits, mean, logvar = paper_vae(torch.rand(2, 1, 270, 480), torch.Generator().manual_seed(0))
    assert logits.shape == (2, 1, 270, 480)
    assert mean.shape == (2, 64) and logvar.shape == (2, 64)


@pytest.mark.parametrize("hw", [(36, 64), (54, 96), (72, 128), (135, 240)])
def test_scaled_variant_round_trips_shape(hw: tuple[int, int]) -> None:
    vae = VAE(*hw)
    with torch.no_grad():
        logits, mean, _ = vae(torch.rand(3, 1, *hw), torch.Generator().manual_seed(0))
    assert logits.shape == (3, 1, *hw)
    assert mean.shape == (3, 64)
    # the same layer names as the original, so the same loader and training code apply
    assert set(vae.state_dict()) == set(VAE(270, 480).state_dict())


def test_layout_rejects_unusable_resolutions() -> None:
    with pytest.raises(ConfigError, match="45x80"):
        dce_layout(45, 80)
    with pytest.raises(ConfigError, match="at least 8x8"):
        dce_layout(4, 64)


def _save_original_style(vae: VAE, path, prefix: str) -> None:
    state = {}
    for key, value in vae.state_dict().items():
        key = "dronet." + key.removeprefix("encoder.") if key.startswith("encoder.") else key
        state[prefix + key] = value.clone()
    torch.save(state, path)


@pytest.mark.parametrize("prefix", ["", "module."])
def test_loader_renames_and_loads_strictly(paper_vae: VAE, tmp_path, prefix: str) -> None:
    path = tmp_path / "dce.pth"
    _save_original_style(paper_vae, path, prefix)
    loaded = load_aerial_gym_weights(path)
    for key, value in paper_vae.state_dict().items():
        assert torch.equal(loaded.state_dict()[key], value), key
    assert not loaded.training


def test_loader_errors(paper_vae: VAE, tmp_path) -> None:
    with pytest.raises(DroneraceError, match="not found"):
        load_aerial_gym_weights(tmp_path / "missing.pth")
    garbage = tmp_path / "garbage.pth"
    garbage.write_bytes(b"not a torch file")
    with pytest.raises(DroneraceError, match="not a readable torch file"):
        load_aerial_gym_weights(garbage)
    state = {("dronet." + k.removeprefix("encoder.") if k.startswith("encoder.") else k): v
             for k, v in paper_vae.state_dict().items()}
    missing = dict(state)
    del missing["dronet.conv0.weight"]
    torch.save(missing, tmp_path / "missing_key.pth")
    with pytest.raises(DroneraceError, match=r"missing \['encoder.conv0.weight'\]"):
        load_aerial_gym_weights(tmp_path / "missing_key.pth")
    extra = dict(state, **{"dronet.conv9.weight": torch.zeros(1)})
    torch.save(extra, tmp_path / "extra_key.pth")
    with pytest.raises(DroneraceError, match=r"unexpected \['encoder.conv9.weight'\]"):
        load_aerial_gym_weights(tmp_path / "extra_key.pth")
    wrong = dict(state, **{"dronet.dense1.bias": torch.zeros(64)})
    torch.save(wrong, tmp_path / "wrong_shape.pth")
    with pytest.raises(DroneraceError, match=r"encoder.dense1.bias \(64,\) \(expected \(128,\)\)"):
        load_aerial_gym_weights(tmp_path / "wrong_shape.pth")
    torch.save([1, 2], tmp_path / "list.pth")
    with pytest.raises(DroneraceError, match="dict of tensors"):
        load_aerial_gym_weights(tmp_path / "list.pth")


def test_save_and_load_dce_round_trip(tmp_path) -> None:
    vae = VAE(36, 64)
    path = save_dce(vae, tmp_path / "enc.pt", {"beta": 3.0})
    loaded = load_dce(path)
    assert loaded.resolution == (36, 64)
    for key, value in vae.state_dict().items():
        assert torch.equal(loaded.state_dict()[key], value)


def test_shipped_encoder_loads_by_name() -> None:
    assert "dce_cpu_36x64" in shipped_encoders()
    vae = load_dce("dce_cpu_36x64")
    assert vae.resolution == (36, 64) and not vae.training


def test_encoder_names_and_paths(tmp_path) -> None:
    with pytest.raises(DroneraceError, match="unknown shipped encoder 'nope'.*shipped: .*dce_cpu_36x64"):
        load_dce("nope")
    assert resolve_encoder(tmp_path / "enc.pt") == tmp_path / "enc.pt"  # paths pass through unchecked
    with pytest.raises(DroneraceError, match="not found"):
        load_dce(tmp_path / "enc.pt")
    with pytest.raises(DroneraceError, match="not found"):
        load_dce("sub/enc")  # a directory part makes it a path, never a shipped name


def test_latent_sampling_uses_generator() -> None:
    vae = VAE(36, 64).eval()
    x = torch.rand(2, 1, 36, 64)
    with torch.no_grad():
        a = vae(x, torch.Generator().manual_seed(3))
        b = vae(x, torch.Generator().manual_seed(3))
        c = vae(x, torch.Generator().manual_seed(4))
    assert torch.equal(a[0], b[0])
    assert not torch.equal(a[0], c[0])
