"""Figures of a training run: the loss curves of ``log.jsonl`` (``losses.png`` of a run, ``loss_curve.png`` of a
bundle). matplotlib is imported when a figure is drawn, so importing this module costs nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .losses import LOSS_TERMS

__all__ = ["plot_losses"]


def plot_losses(log_path: str | Path, png_path: str | Path, smooth: int = 50) -> None:
    """Loss curves from ``log.jsonl`` (one panel per term, log scale, moving average; validation as dots)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    train, val = [], []
    with open(log_path, "r", encoding="utf-8") as f:
        for line in f:
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            (val if r.get("split") == "val" else train).append(r)
    if not train:
        return
    keys = ["total"] + LOSS_TERMS + ["adv_gen", "disc"]
    fig, axes = plt.subplots(3, 4, figsize=(16, 10))
    steps = np.array([r["step"] for r in train])
    for ax, k in zip(axes.ravel(), keys):
        y = np.array([r.get(k, np.nan) for r in train], np.float64)
        if not np.isfinite(y).any():  # a term this log does not have (older runs)
            ax.set_visible(False)
            continue
        ax.plot(steps, y, color="0.8", lw=0.5)
        if len(y) >= 2:
            n = max(1, min(smooth, len(y) // 5 or 1))
            ys = np.convolve(y, np.ones(n) / n, mode="valid")
            ax.plot(steps[n - 1 :], ys, color="C0", lw=1.2, label="train")
        if val:
            ax.plot([r["step"] for r in val], [r.get(k, np.nan) for r in val], "o-", color="C3", ms=3, lw=1, label="val")
        ax.set_title(k)
        if np.nanmin(y) > 0:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes.ravel()[0].legend()
    fig.tight_layout()
    fig.savefig(png_path, dpi=80)
    plt.close(fig)
