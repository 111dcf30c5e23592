"""The temporal dilated convolutional networks (TDCN): the generator and the discriminator.

Layout of both (as in the paper, after VideoPose3D):
  Conv(k=3, d=1, C) -> residual blocks [Conv(k=3, d_i, C) -> Conv(k=1, C)] -> Conv(k=1, C) -> Conv(k=1, out),
every conv except the last followed by BatchNorm, LeakyReLU and dropout. Convolutions are *valid* (no padding):
an input of ``T + receptive_field - 1`` frames gives ``T`` outputs, and each residual is sliced to the block's
output frames, symmetrically (centred model) or from the right (causal model, ablation A5: output t sees only
frames <= t).

Generator: dilations (3, 9, 27) -> receptive field 81 (40 frames each side). Input ``(N, T + 80, 223)`` (NTC,
normalised, edge-padded) -> ``(N, T, 91)`` (raw q^B then r^B). Optional ``input_skip`` (a project addition,
off in the paper config): the source's q and r (de-normalised from the centre input frames) are added to the
output, so the network learns a correction of the copy retarget. Optional ``self_reference`` (a project addition,
issue 19; needs ``input_skip``): ``forward(x, x_ref)`` gives ``copy + D(x) - D(x_ref)`` with ``D`` the network's
correction and ``x_ref`` = x with its s block replaced by the reference target (the source's proportions at the
target's size, ``features.reference_offsets``), in one pass of batch 2N; where the target has the source's
proportions x_ref = x and the output is the copy, whatever the weights. Dropout masks are shared by the two halves
(``PairedDropout``) so that this holds in training too; BatchNorm sees the 2N batch.

Discriminator: dilations (2, 4, 8) -> receptive field 31 (ablation A4: (3, 9, 27) -> 81), input
``(N, T + rf - 1, F)`` (NTC) -> per-frame LSGAN scores ``(N, T)``.
"""

from __future__ import annotations

import copy
from pathlib import Path

import torch
import torch.nn as nn

from .features import NUM_INPUT, NUM_OUTPUT, SLICES
from .skeleton import NUM_JOINTS

__all__ = [
    "GENERATOR_DILATIONS",
    "DISCRIMINATOR_DILATIONS",
    "DISC_NUM_FEATURES",
    "ConvUnit",
    "TemporalConvNet",
    "Generator",
    "Discriminator",
    "receptive_field",
    "fold_batchnorm",
    "export_generator",
    "build_generator",
    "build_discriminator",
    "load_generator",
]

GENERATOR_DILATIONS = (3, 9, 27)
DISCRIMINATOR_DILATIONS = {31: (2, 4, 8), 81: (3, 9, 27)}
# discriminator inputs per frame: 21 joint displacement magnitudes, 1 root displacement, 21 bone lengths
DISC_NUM_FEATURES = (NUM_JOINTS - 1) + 1 + (NUM_JOINTS - 1)


def receptive_field(dilations, kernel_size: int = 3) -> int:
    """Frames seen by one output of ``Conv(k, 1)`` followed by blocks ``Conv(k, d_i) -> Conv(1)``."""
    return 1 + (kernel_size - 1) * (1 + sum(dilations))


class PairedDropout(nn.Dropout):
    """Dropout that, while ``paired`` is set, draws one mask for the first half of the batch and uses it for the
    second half too (the self-referenced pass: ``D(x) - D(x_ref)`` must vanish when ``x_ref = x``, in training
    as well). No state: checkpoints of nn.Dropout load unchanged."""

    paired: bool = False

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not (self.paired and self.training and self.p > 0):
            return super().forward(x)
        n = x.shape[0] // 2
        keep = torch.empty_like(x[:n]).bernoulli_(1.0 - self.p) / (1.0 - self.p)
        return x * torch.cat((keep, keep), dim=0)


class ConvUnit(nn.Module):
    """Conv1d (valid) -> BatchNorm1d -> LeakyReLU -> Dropout. Input/output ``(N, C, T)``."""

    def __init__(self, cin: int, cout: int, kernel_size: int, dilation: int, dropout: float, slope: float):
        super().__init__()
        self.conv = nn.Conv1d(cin, cout, kernel_size, dilation=dilation, bias=False)
        self.bn: nn.Module = nn.BatchNorm1d(cout, momentum=0.1)
        self.act = nn.LeakyReLU(slope)
        self.drop = PairedDropout(dropout)

    @property
    def shrink(self) -> int:
        """Frames a valid convolution removes: ``(kernel_size - 1) * dilation``."""
        return (self.conv.kernel_size[0] - 1) * self.conv.dilation[0]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, C_in, T)`` -> ``(N, C_out, T - shrink)``."""
        return self.drop(self.act(self.bn(self.conv(x))))


class ResBlock(nn.Module):
    """Dilated ConvUnit -> pointwise ConvUnit, plus the input sliced to the output frames (centred or causal)."""

    def __init__(self, width: int, dilation: int, kernel_size: int, dropout: float, slope: float, causal: bool):
        super().__init__()
        self.dilated = ConvUnit(width, width, kernel_size, dilation, dropout, slope)
        self.pointwise = ConvUnit(width, width, 1, 1, dropout, slope)
        self.causal = causal

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, C, T)`` -> ``(N, C, T - shrink)``."""
        s = self.dilated.shrink
        if self.causal:
            res = x[:, :, s:]
        else:
            res = x[:, :, s // 2 : -(s // 2)]  # constant slice bounds (no shape arithmetic in the ONNX graph)
        return res + self.pointwise(self.dilated(x))


class TemporalConvNet(nn.Module):
    """Generic TDCN on ``(N, C_in, T_in)`` -> ``(N, C_out, T_in - receptive_field + 1)``."""

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        width: int,
        dilations=GENERATOR_DILATIONS,
        kernel_size: int = 3,
        dropout: float = 0.1,
        slope: float = 0.2,
        causal: bool = False,
    ):
        super().__init__()
        self.dilations = tuple(int(d) for d in dilations)
        self.kernel_size = kernel_size
        self.causal = causal
        self.expand = ConvUnit(in_channels, width, kernel_size, 1, dropout, slope)
        self.blocks = nn.ModuleList(ResBlock(width, d, kernel_size, dropout, slope, causal) for d in self.dilations)
        self.extra = ConvUnit(width, width, 1, 1, dropout, slope)
        self.head = nn.Conv1d(width, out_channels, 1)

    def receptive_field(self) -> int:
        """Input frames one output frame sees (81 for the generator)."""
        return receptive_field(self.dilations, self.kernel_size)

    @property
    def pad_left(self) -> int:
        """Input frames needed before the first output frame."""
        rf = self.receptive_field()
        return rf - 1 if self.causal else (rf - 1) // 2

    @property
    def pad_right(self) -> int:
        """Input frames needed after the last output frame."""
        rf = self.receptive_field()
        return 0 if self.causal else (rf - 1) // 2

    def forward_nct(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, C_in, T_in)`` -> ``(N, C_out, T_in - receptive_field + 1)``."""
        x = self.expand(x)
        for b in self.blocks:
            x = b(x)
        return self.head(self.extra(x))


class Generator(TemporalConvNet):
    """The retargeting generator. ``forward``: ``(N, T + 80, 223)`` (normalised) -> ``(N, T, 91)`` (raw)."""

    def __init__(
        self,
        width: int = 1024,
        dropout: float = 0.1,
        slope: float = 0.2,
        causal: bool = False,
        input_skip: bool = False,
        in_channels: int = NUM_INPUT,
        out_channels: int = NUM_OUTPUT,
        self_reference: bool = False,
    ):
        super().__init__(in_channels, out_channels, width, GENERATOR_DILATIONS, 3, dropout, slope, causal)
        assert self.receptive_field() == 81, self.receptive_field()
        self.input_skip = bool(input_skip)
        if self_reference and not self.input_skip:
            raise ValueError("model.self_reference needs model.input_skip: the output is the copy plus a correction")
        self.self_reference = bool(self_reference)
        # input normalisation, kept with the weights (used by input_skip; the exporter reads it for model.json)
        self.register_buffer("in_mean", torch.zeros(in_channels))
        self.register_buffer("in_std", torch.ones(in_channels))
        if self.input_skip:
            # start exactly from the copy retarget: a zero last layer (a small random one made the root jitter
            # by about 1 cm per frame at step 0, 40 cm/s of foot skate)
            nn.init.zeros_(self.head.weight)
            nn.init.zeros_(self.head.bias)

    def set_normalisation(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        """Store the input normalisation, mean and std ``(223,)``, with the weights."""
        self.in_mean.copy_(torch.as_tensor(mean, dtype=torch.float32))
        self.in_std.copy_(torch.as_tensor(std, dtype=torch.float32))

    def copy_output(self, x: torch.Tensor) -> torch.Tensor:
        """The copy retarget's raw output ``(N, T, 91)`` (the source's q and r, de-normalised from the centre
        input frames; causal: the last) of a normalised input ``(N, T + pad_left + pad_right, 223)``."""
        xc = x[:, self.pad_left : -self.pad_right, :] if self.pad_right > 0 else x[:, self.pad_left :, :]
        q = xc[..., SLICES["q"]] * self.in_std[SLICES["q"]] + self.in_mean[SLICES["q"]]
        r = xc[..., SLICES["r"]] * self.in_std[SLICES["r"]] + self.in_mean[SLICES["r"]]
        return torch.cat((q, r), dim=-1)

    def _pair_dropout(self, on: bool) -> None:
        for m in self.modules():
            if isinstance(m, PairedDropout):
                m.paired = on

    def forward_plain(self, x: torch.Tensor) -> torch.Tensor:
        """The network without the reference pass: ``D(x)``, plus the copy with ``input_skip`` (the graph the
        exporter traces; a self-referenced model wraps it)."""
        y = self.forward_nct(x.transpose(1, 2)).transpose(1, 2)
        return y + self.copy_output(x) if self.input_skip else y

    def forward(self, x: torch.Tensor, x_ref: torch.Tensor | None = None) -> torch.Tensor:
        """``(N, T + pad_left + pad_right, 223)`` normalised -> ``(N, T, 91)`` raw q^B (unnormalised quaternions)
        and r^B (in L(target)).

        With ``x_ref`` (the same shape; x with the reference target's s block, normalised alike) the output is
        self-referenced: ``copy(x) + D(x) - D(x_ref)``, the two corrections from one pass of batch 2N. A model
        built with ``self_reference`` must be given ``x_ref``; one without it refuses it."""
        if x_ref is None:
            if self.self_reference:
                raise ValueError("this generator is self-referenced (model.self_reference): call it with x_ref")
            return self.forward_plain(x)
        if not self.self_reference:
            raise ValueError("x_ref given to a generator without model.self_reference")
        if x_ref.shape != x.shape:
            raise ValueError(f"x_ref shape {tuple(x_ref.shape)} != x shape {tuple(x.shape)}")
        n = x.shape[0]
        self._pair_dropout(True)
        try:
            d = self.forward_nct(torch.cat((x, x_ref), dim=0).transpose(1, 2)).transpose(1, 2)
        finally:
            self._pair_dropout(False)
        return self.copy_output(x) + (d[:n] - d[n:])


class Discriminator(TemporalConvNet):
    """Patch discriminator: ``(N, T + rf - 1, 43)`` -> scores ``(N, T)`` (LSGAN, real -> 1)."""

    def __init__(
        self,
        width: int = 256,
        receptive_field: int = 31,
        dropout: float = 0.1,
        slope: float = 0.2,
        causal: bool = False,
        in_channels: int = DISC_NUM_FEATURES,
    ):
        if receptive_field not in DISCRIMINATOR_DILATIONS:
            raise ValueError(f"discriminator receptive field must be one of {sorted(DISCRIMINATOR_DILATIONS)}")
        super().__init__(in_channels, 1, width, DISCRIMINATOR_DILATIONS[receptive_field], 3, dropout, slope, causal)
        assert self.receptive_field() == receptive_field

    def apply_spectral_norm(self) -> "Discriminator":
        """Spectral normalisation (Miyato et al. 2018) on every convolution, BatchNorm removed (the usual
        SN discriminator; config ``model.disc_spectral_norm``, one of the issue-11 balancing options)."""
        for m in list(self.modules()):
            if isinstance(m, ConvUnit):
                m.bn = nn.Identity()
        for m in list(self.modules()):
            if isinstance(m, nn.Conv1d):
                nn.utils.parametrizations.spectral_norm(m)
        return self

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(N, T + rf - 1, 43)`` -> per-frame scores ``(N, T)``."""
        return self.forward_nct(x.transpose(1, 2))[:, 0, :]


# ----------------------------------------------------------------------------------------------- construction


def build_generator(config: dict) -> Generator:
    """The generator of a config's ``model`` section (width, dropout, leaky_slope, causal, input_skip,
    self_reference)."""
    m = config.get("model", {})
    return Generator(
        width=int(m.get("width", 1024)),
        dropout=float(m.get("dropout", 0.1)),
        slope=float(m.get("leaky_slope", 0.2)),
        causal=bool(m.get("causal", False)),
        input_skip=bool(m.get("input_skip", False)),
        self_reference=bool(m.get("self_reference", False)),
    )


def build_discriminator(config: dict) -> Discriminator:
    """The discriminator of a config's ``model`` section (disc_width, disc_receptive_field, disc_dropout,
    disc_spectral_norm)."""
    m = config.get("model", {})
    d = Discriminator(
        width=int(m.get("disc_width", 256)),
        receptive_field=int(m.get("disc_receptive_field", 31)),
        dropout=float(m.get("disc_dropout", m.get("dropout", 0.1))),
        slope=float(m.get("leaky_slope", 0.2)),
        causal=bool(m.get("causal", False)),
    )
    return d.apply_spectral_norm() if m.get("disc_spectral_norm", False) else d


# ----------------------------------------------------------------------------------------------- export


@torch.no_grad()
def fold_batchnorm(model: nn.Module) -> nn.Module:
    """A copy of ``model`` in eval mode with every ConvUnit's BatchNorm folded into its conv (bias added) and
    dropout removed; the result computes what ``model.eval()`` computes (to float rounding)."""
    m = copy.deepcopy(model).eval()
    for unit in m.modules():
        if isinstance(unit, ConvUnit) and isinstance(unit.bn, nn.modules.batchnorm._BatchNorm):
            bn, conv = unit.bn, unit.conv
            scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
            w = conv.weight * scale[:, None, None]
            b = bn.bias - bn.running_mean * scale
            if conv.bias is not None:
                b = b + conv.bias * scale
            new = nn.Conv1d(
                conv.in_channels, conv.out_channels, conv.kernel_size[0], dilation=conv.dilation[0], bias=True
            ).to(w.device, w.dtype)
            new.weight.copy_(w)
            new.bias.copy_(b)
            unit.conv = new
            unit.bn = nn.Identity()
            unit.drop = nn.Identity()
    return m


def export_generator(generator: Generator) -> Generator:
    """The module the ONNX exporter traces: BatchNorm folded, dropout removed, eval mode, float32, CPU."""
    return fold_batchnorm(generator).float().cpu().eval()


def load_generator(checkpoint_path: str | Path, map_location: str = "cpu"):
    """Load a training checkpoint.

    Returns ``(generator, config, normalisation)``: the Generator in eval mode (BatchNorm not folded; call
    ``export_generator`` for the export graph), the training config dict, and
    ``{"mean": float32 (223,) numpy, "std": float32 (223,) numpy}``. Extra useful attributes on the generator:
    ``receptive_field()``, ``pad_left``, ``pad_right``, ``causal``; the checkpoint step is in
    ``config["_checkpoint"]["step"]``.
    """
    ckpt = torch.load(str(checkpoint_path), map_location=map_location, weights_only=False)
    config = dict(ckpt["config"])
    gen = build_generator(config)
    gen.load_state_dict(ckpt["generator"])
    gen.eval()
    # Checkpoints from before the std floor stored constant channels as 1 and kept noise-level stds: apply the
    # floor (training/normalisation.py) so the graph's input skip, model.json and evaluation all use it.
    from .normalisation import floor_std, raw_std

    floored = floor_std(raw_std(gen.in_std.detach().cpu().numpy()))
    gen.set_normalisation(gen.in_mean.detach().clone(), torch.as_tensor(floored, dtype=torch.float32))
    norm = {"mean": gen.in_mean.detach().cpu().numpy().copy(), "std": gen.in_std.detach().cpu().numpy().copy()}
    config["_checkpoint"] = {"step": int(ckpt.get("step", 0)), "path": str(checkpoint_path)}
    return gen, config, norm


def count_parameters(model: nn.Module) -> int:
    """The number of trainable parameters."""
    return sum(p.numel() for p in model.parameters())
