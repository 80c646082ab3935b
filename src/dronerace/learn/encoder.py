"""The Deep Collision Encoder (DCE): a ResNet-8 style VAE that compresses a depth image to 64 numbers.

At 270x480 the layers are exactly those of the Aerial Gym DCE (aerial-gym-dce.md §2.1): the
encoder has 2,123,840 parameters and the decoder 9,342,833, and the module names equal the
original state-dict keys (``encoder.conv0``, ..., ``img_decoder.deconv7``), so the published
weights load strictly after :func:`load_aerial_gym_weights`'s renames.

For other resolutions (the ``cpu`` profile's small images) :func:`dce_layout` keeps every layer,
kernel and channel count and adapts only strides and paddings so that the two branches of each
residual block still meet; the bottleneck size, and so ``dense0`` / ``dense1`` of the decoder,
follow from the resolution.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor, nn

from dronerace.cfg import data_path, show
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import LOAD_ERRORS, atomic_save

LATENT_DIM = 64
"""Size of the DCE latent (mean and log-variance each have this many values)."""
PAPER_RESOLUTION = (270, 480)
"""(H, W) px of the original DCE input."""

_STEMS = tuple((s0, p0, s01, p01) for s0, s01 in ((2, 2), (2, 1), (1, 2), (1, 1))
               for p0 in (2, 1, 3) for p01 in (2, 1, 3, 0))
"""Candidate (conv0 stride, conv0 padding, conv0_1 stride, conv0_1 padding): most downsampling
first, then paddings closest to the original (2, 2, 2, 2)."""
_DECONV_KERNELS = (3, 5, 6, 6, 4)
_DECONV_STRIDES = (1, 2, 4, 2, 2)
_DECONV_CHANNELS = (128, 128, 64, 32, 16, 1)
_DECONV_NAMES = ("deconv1", "deconv2", "deconv4", "deconv6", "deconv7")


@dataclass(frozen=True)
class DceLayout:
    """Strides, paddings and feature-map sizes of one DCE instance; built by :func:`dce_layout`."""

    height: int
    """Input height [px]."""
    width: int
    """Input width [px]."""
    conv0_stride: int
    conv0_pad: int
    conv0_1_stride: int
    conv0_1_pad: int
    conv3_stride: int
    """2 with no padding (original) when the block-2 output is at least 5x5, else 1 with padding 2."""
    conv3_pad: int
    bottleneck_hw: tuple[int, int]
    """Block-2 output size (h, w) px: the decoder's reshape target (9x15 at 270x480)."""
    flat_dim: int
    """dense0 input features: 128 * conv3_0 output h * w (2304 at 270x480)."""
    deconv_pad: tuple[tuple[int, int], ...]
    """Per transposed conv, (pad_h, pad_w)."""
    deconv_out_pad: tuple[tuple[int, int], ...]
    """Per transposed conv, (output_padding_h, output_padding_w)."""


def dce_layout(height: int, width: int) -> DceLayout:
    """The DCE layout for an (H, W) depth image; ConfigError when no stride choice fits.

    Args:
        height: H px. width: W px.
    """
    if height < 8 or width < 8:
        raise ConfigError(f"DCE input {height}x{width}: the encoder needs at least 8x8 pixels")
    for s0, p0, s01, p01 in _STEMS:
        layout = _try_layout(height, width, s0, p0, s01, p01)
        if layout is not None:
            return layout
    raise ConfigError(f"DCE input {height}x{width}: no stride choice makes the residual branches meet; "
                      "use e.g. 36x64, 54x96, 72x128, 135x240 or 270x480")


class DepthEncoder(nn.Module):
    """Depth image -> (mean, log-variance) of the 64-d latent. Layer names match the Aerial Gym keys."""

    def __init__(self, layout: DceLayout) -> None:
        super().__init__()
        self.layout = layout
        self.conv0 = nn.Conv2d(1, 32, 5, stride=layout.conv0_stride, padding=layout.conv0_pad)
        self.conv0_1 = nn.Conv2d(32, 32, 3, stride=layout.conv0_1_stride, padding=layout.conv0_1_pad)
        self.conv1_0 = nn.Conv2d(32, 32, 5, stride=2, padding=1)
        self.conv1_1 = nn.Conv2d(32, 64, 3, stride=1, padding=1)
        self.conv0_jump_2 = nn.Conv2d(32, 64, 4, stride=2, padding=1)
        self.conv2_0 = nn.Conv2d(64, 64, 5, stride=2, padding=2)
        self.conv2_1 = nn.Conv2d(64, 128, 3, stride=2, padding=1)
        self.conv1_jump_3 = nn.Conv2d(64, 128, 5, stride=4, padding=(2, 1))
        self.conv3_0 = nn.Conv2d(128, 128, 5, stride=layout.conv3_stride, padding=layout.conv3_pad)
        self.dense0 = nn.Linear(layout.flat_dim, 512)
        self.dense1 = nn.Linear(512, 2 * LATENT_DIM)
        self.elu = nn.ELU()

    def forward(self, depth: Tensor) -> tuple[Tensor, Tensor]:
        """Encode.

        Args:
            depth: (B, 1, H, W) normalized depth in [0, 1] (1 = far).

        Returns:
            mean (B, 64) and log-variance (B, 64) of the latent.
        """
        x0 = self.elu(self.conv0_1(self.conv0(depth)))
        x1 = self.elu(self.conv1_1(self.conv1_0(x0)) + self.conv0_jump_2(x0))
        x2 = self.elu(self.conv2_1(self.conv2_0(x1)) + self.conv1_jump_3(x1))
        h = self.dense1(self.elu(self.dense0(self.conv3_0(x2).flatten(1))))
        return h[:, :LATENT_DIM], h[:, LATENT_DIM:]


class DepthDecoder(nn.Module):
    """Latent -> collision-image logits (B, 1, H, W); sigmoid gives the image. Names match Aerial Gym."""

    def __init__(self, layout: DceLayout) -> None:
        super().__init__()
        self.bottleneck_hw = layout.bottleneck_hw
        h, w = layout.bottleneck_hw
        self.dense = nn.Linear(LATENT_DIM, 512)
        self.dense1 = nn.Linear(512, 128 * h * w)
        for i, name in enumerate(_DECONV_NAMES):
            self.add_module(name, nn.ConvTranspose2d(
                _DECONV_CHANNELS[i], _DECONV_CHANNELS[i + 1], _DECONV_KERNELS[i], stride=_DECONV_STRIDES[i],
                padding=layout.deconv_pad[i], output_padding=layout.deconv_out_pad[i]))

    def forward(self, z: Tensor) -> Tensor:
        """Decode. z: (B, 64). Returns (B, 1, H, W) logits."""
        x = self.dense1(torch.relu(self.dense(z))).view(z.shape[0], 128, *self.bottleneck_hw)
        layers = [getattr(self, name) for name in _DECONV_NAMES]
        for layer in layers[:-1]:
            x = torch.relu(layer(x))
        return layers[-1](x)


class VAE(nn.Module):
    """The DCE: :class:`DepthEncoder` as ``encoder`` and :class:`DepthDecoder` as ``img_decoder``."""

    def __init__(self, height: int = PAPER_RESOLUTION[0], width: int = PAPER_RESOLUTION[1]) -> None:
        super().__init__()
        layout = dce_layout(height, width)
        self.encoder = DepthEncoder(layout)
        self.img_decoder = DepthDecoder(layout)

    @property
    def resolution(self) -> tuple[int, int]:
        """(H, W) px of the expected input."""
        return self.encoder.layout.height, self.encoder.layout.width

    def forward(self, depth: Tensor, generator: torch.Generator | None = None) -> tuple[Tensor, Tensor, Tensor]:
        """Reconstruct. depth: (B, 1, H, W). Returns logits (B, 1, H, W), mean (B, 64), log-variance (B, 64)."""
        mean, logvar = self.encoder(depth)
        z = sample_latent(mean, logvar, generator)
        return self.img_decoder(z), mean, logvar


def sample_latent(mean: Tensor, logvar: Tensor, generator: torch.Generator | None) -> Tensor:
    """z = mean + eps * exp(logvar / 2), eps ~ N(0, 1) drawn from ``generator``. All (B, 64)."""
    eps = torch.randn(mean.shape, generator=generator, device=mean.device, dtype=mean.dtype)
    return mean + eps * torch.exp(0.5 * logvar)


def load_aerial_gym_weights(path: str | Path) -> VAE:
    """Load a full-VAE state dict saved by Aerial Gym (keys may start with ``module.`` / ``dronet.``).

    The keys are renamed (``module.`` stripped, ``dronet.`` -> ``encoder.``) and loaded strictly
    into the 270x480 :class:`VAE`. Raises DroneraceError for a missing file, a file that is not a
    tensor state dict, or missing / unexpected keys / wrong shapes.
    """
    return _from_aerial_gym(_read(Path(path)), str(path))


def shipped_encoders() -> list[str]:
    """Names of the encoders shipped in ``data/encoders`` (pretrained by ``dronerace pretrain-encoder``)."""
    return sorted(p.stem for p in _ENCODER_DIR.glob("*.pt"))


def resolve_encoder(path: str | Path) -> Path:
    """``path`` itself, or the shipped file when ``path`` is a bare name (no directory, no suffix)."""
    path = Path(path)
    if path.parent != Path(".") or path.suffix:
        return path
    shipped = _ENCODER_DIR / f"{path}.pt"
    if not shipped.is_file():
        raise DroneraceError(f"unknown shipped encoder {show(str(path), 60)} (a file path needs a suffix such as .pt); "
                             f"shipped: {', '.join(shipped_encoders()) or 'none'}")
    return shipped


def _read(path: Path) -> object:
    if not path.is_file():
        raise DroneraceError(f"{path}: DCE weight file not found")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except LOAD_ERRORS as exc:  # any unpickling / format error is a bad file for the user
        raise DroneraceError(f"{path}: not a readable torch file ({type(exc).__name__}: {exc})") from None


def _from_aerial_gym(state: object, source: str) -> VAE:
    if not isinstance(state, dict) or not all(isinstance(v, Tensor) for v in state.values()):
        raise DroneraceError(f"{source}: expected a dict of tensors (a VAE state dict)")
    vae = VAE(*PAPER_RESOLUTION)
    load_vae_state(vae, {_rename(k): v for k, v in state.items()}, source)
    return vae.eval()


def load_vae_state(vae: VAE, state: dict[str, Tensor], source: str) -> None:
    """Strict ``load_state_dict`` with a one-line DroneraceError naming the offending keys."""
    own = vae.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    if missing or unexpected:
        raise DroneraceError(f"{source}: VAE keys do not match: missing {missing[:4]}{'...' if len(missing) > 4 else ''}"
                             f", unexpected {unexpected[:4]}{'...' if len(unexpected) > 4 else ''}")
    wrong = [f"{k} {tuple(v.shape)} (expected {tuple(own[k].shape)})" for k, v in state.items()
             if v.shape != own[k].shape]
    if wrong:
        raise DroneraceError(f"{source}: VAE tensor shapes do not match: {', '.join(wrong[:3])}")
    vae.load_state_dict(state, strict=True)


def _rename(key: str) -> str:
    key = key.removeprefix("module.")
    return "encoder." + key.removeprefix("dronet.") if key.startswith("dronet.") else key


def _conv_out(n: int, k: int, s: int, p: int) -> int:
    return (n + 2 * p - k) // s + 1


def _try_layout(height: int, width: int, s0: int, p0: int, s01: int, p01: int) -> DceLayout | None:
    def encode(n: int, skip_pad: int) -> int | None:
        """Block-2 output size along one axis, None when a residual block's branches differ."""
        n0 = _conv_out(_conv_out(n, 5, s0, p0), 3, s01, p01)
        main1, skip1 = _conv_out(_conv_out(n0, 5, 2, 1), 3, 1, 1), _conv_out(n0, 4, 2, 1)
        if main1 != skip1 or main1 < 1:
            return None
        mid2 = _conv_out(main1, 5, 2, 2)
        main2, skip2 = _conv_out(mid2, 3, 2, 1), _conv_out(main1, 5, 4, skip_pad)
        return main2 if main2 == skip2 and main2 >= 1 else None

    bh, bw = encode(height, 2), encode(width, 1)
    if bh is None or bw is None:
        return None
    s3, p3 = (2, 0) if min(bh, bw) >= 5 else (1, 2)
    out_h, out_w = _conv_out(bh, 5, s3, p3), _conv_out(bw, 5, s3, p3)
    deconv = [_deconv_pads(bh, height), _deconv_pads(bw, width)]
    if deconv[0] is None or deconv[1] is None:
        return None
    return DceLayout(
        height=height, width=width, conv0_stride=s0, conv0_pad=p0, conv0_1_stride=s01, conv0_1_pad=p01,
        conv3_stride=s3, conv3_pad=p3, bottleneck_hw=(bh, bw), flat_dim=128 * out_h * out_w,
        deconv_pad=tuple(zip(deconv[0][0], deconv[1][0])),
        deconv_out_pad=tuple(zip(deconv[0][1], deconv[1][1])))


def _deconv_pads(bottleneck: int, full: int) -> tuple[list[int], list[int]] | None:
    """Paddings that take the decoder from the bottleneck size to ``full`` along one axis.

    Targets: full -> ceil(full/2) -> ceil(/2) -> ceil(/4) reversed, with the first transposed
    conv (stride 1) keeping the bottleneck size. out = (in-1)*s - 2p + k + op, 0 <= op < s.
    """
    t6 = -(-full // 2)
    t4 = -(-t6 // 2)
    targets = [bottleneck, -(-t4 // 4), t4, t6, full]
    pads, out_pads, size = [], [], bottleneck
    for k, s, t in zip(_DECONV_KERNELS, _DECONV_STRIDES, targets):
        d = (size - 1) * s + k - t
        p = -(-d // 2)
        op = 2 * p - d
        if d < 0 or p > k - 1 or op >= s:
            return None
        pads.append(p)
        out_pads.append(op)
        size = t
    return pads, out_pads


_ENCODER_DIR = data_path("encoders")
"""Shipped pretrained encoders (``<name>.pt``, :func:`save_dce` format)."""

DCE_FORMAT = "dronerace-dce-1"
"""Marker of the weight files written by :func:`save_dce`."""


def save_dce(vae: VAE, path: Path, extra: dict | None = None) -> Path:
    """Write ``{"format", "resolution", "vae_state_dict", **extra}`` atomically (loads with weights_only)."""
    state = {"format": DCE_FORMAT, "resolution": list(vae.resolution),
             "vae_state_dict": {k: v.detach().cpu() for k, v in vae.state_dict().items()}, **(extra or {})}
    return atomic_save(state, Path(path))


def load_dce(path: str | Path) -> VAE:
    """A VAE from a :func:`save_dce` file, or from an Aerial Gym state dict (then 270x480).

    ``path`` may also be the bare name of a shipped encoder (``data/encoders/<name>.pt``, see
    :func:`shipped_encoders`), e.g. ``dce_cpu_36x64``.
    """
    path = resolve_encoder(path)
    data = _read(path)
    if not (isinstance(data, dict) and data.get("format") == DCE_FORMAT):
        return _from_aerial_gym(data, str(path))
    height, width = (int(x) for x in data["resolution"])
    vae = VAE(height, width)
    load_vae_state(vae, data["vae_state_dict"], str(path))
    return vae.eval()
