"""Figures of `npm run evaluate -- ... --plots docs` (matplotlib, Agg; no display needed).

    .venv/bin/python tools/eval/plots.py --data report.plots.json [--out-dir docs]

The data file is written by tools/eval/evaluate.ts next to its report (``<report>.plots.json``): the model, the
per-method averages (with the per-joint MSE_h) and, for a few clips retargeted onto one target, the root
trajectories, the foot heights and the source's foot contacts. Writes:

- ``eval-root-trajectories.png``: top view (x, z) of the root for the source and each method, one panel per clip
  (the paper's Figure 5b). Each method's first frame is moved horizontally onto the copy's, as MSE_h aligns them.
- ``eval-foot-height.png``: world height of the left foot and toe joints over time (first 12 s) for the source
  and each method, the source's contact frames shaded (the frames foot skate is measured on).
- ``eval-per-joint-error.png``: MSE_h per joint (cm, against the copy reference), averaged over every
  (clip, target) pair, per method; and the same for the pose alone (every frame's root moved onto the copy's),
  which separates drift of the root trajectory from errors of the pose.
- ``eval-self-contact.png``: per target and method, the limb-body penetration (mean over clips of the mean over
  frames of the deepest capsule overlap, cm; and the largest frame over clips) and the hand-contact error (hip
  heights, mean over clips with source hand contacts; empty without any), from the report's ``per_target``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLE = {
    "source": dict(color="black", lw=1.6, ls="-"),
    "copy": dict(color="tab:blue", lw=1.4, ls="-"),
    "tdcn": dict(color="tab:red", lw=1.4, ls="-"),
    "three": dict(color="tab:green", lw=1.1, ls="--"),
    "three-aligned": dict(color="tab:olive", lw=1.1, ls=":"),
    "tdcn-clean": dict(color="tab:purple", lw=1.1, ls="-."),
    "copy-clean": dict(color="tab:cyan", lw=1.1, ls="-."),
}
ORDER = ["source", "copy", "tdcn", "tdcn-clean", "copy-clean", "three", "three-aligned"]


def _model_note(model: dict | None) -> str:
    if not model:
        return "no model"
    if model.get("error"):
        return f"model not loaded ({model['error']})"
    s = f"model {model.get('name', model.get('dir'))}"
    if model.get("steps") is not None:
        s += f", {model['steps']} steps"
    if model.get("untrained"):
        s += " - UNTRAINED dry run: tdcn curves are meaningless"
    return s


def _save(fig, path: Path, title: str, dpi: int) -> Path:
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _methods(series: dict) -> list[str]:
    return [m for m in ORDER if m in series] + [m for m in series if m not in ORDER]


def root_trajectories(plots: list[dict], model: dict | None, out: Path) -> Path:
    n = len(plots)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.0), squeeze=False)
    for ax, p in zip(axes[0], plots):
        for m in _methods(p["root"]):
            xz = np.asarray(p["root"][m], float)
            ax.plot(xz[:, 0], xz[:, 1], label=m, **STYLE.get(m, {}))
            ax.plot(xz[:1, 0], xz[:1, 1], "o", color=STYLE.get(m, {}).get("color", "gray"), ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("z (cm)")
        ax.set_title(f"{p['file']} -> {p['target']}\nH source {p['heights']['source']:.0f} cm, target {p['heights']['target']:.0f} cm", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, out / "eval-root-trajectories.png", f"Root trajectories, top view (dot = first frame); {_model_note(model)}", dpi=110)


def foot_height(plots: list[dict], model: dict | None, out: Path, seconds: float = 12.0) -> Path:
    n = len(plots)
    fig, axes = plt.subplots(n, 2, figsize=(13, 2.9 * n), squeeze=False)
    for row, p in zip(axes, plots):
        fps = float(p["fps"])
        F = min(p["frames"], int(round(seconds * fps)))
        t = np.arange(F) / fps
        for ax, joint in zip(row, ["LeftFoot", "LeftToeBase"]):
            c = np.asarray(p["contacts"][joint][:F], bool)
            # shade contact runs
            edges = np.flatnonzero(np.diff(np.concatenate([[0], c.astype(int), [0]])))
            for a, b in zip(edges[::2], edges[1::2]):
                ax.axvspan(t[a], t[min(b, F) - 1] + 1 / fps, color="0.85", lw=0)
            for m in _methods(p["foot"]):
                ax.plot(t, np.asarray(p["foot"][m][joint][:F], float), label=m, **STYLE.get(m, {}))
            ax.set_title(f"{p['file']} -> {p['target']}: {joint} height (grey = source contact)", fontsize=9)
            ax.set_xlabel("time (s)")
            ax.set_ylabel("y (cm)")
            ax.grid(alpha=0.3)
        row[0].legend(fontsize=8, ncol=3)
    return _save(fig, out / "eval-foot-height.png", f"Foot height over time; {_model_note(model)}", dpi=100)


def per_joint(methods: dict, model: dict | None, out: Path) -> Path:
    shown = [m for m in ORDER if m in methods and m != "copy" and methods[m].get("per_joint_mse_h")]
    shown += [m for m in methods if m not in ORDER and m != "copy" and methods[m].get("per_joint_mse_h")]
    joints = list(next(iter(methods.values()))["per_joint_mse_h"].keys()) if methods else []
    panels = [("per_joint_mse_h", "mse_h_long", "MSE_h (cm): first-frame root aligned, root drift included"),
              ("per_joint_pose_mse_h", "mse_h_pose", "pose only (cm): every frame's root moved onto the copy's")]
    panels = [p for p in panels if any(methods[m].get(p[0]) for m in shown)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(13, 3.9 * len(panels)), squeeze=False)
    w = 0.8 / max(1, len(shown))
    x = np.arange(len(joints))
    for ax, (key, mean_key, title) in zip(axes[:, 0], panels):
        for k, m in enumerate(shown):
            v = [methods[m].get(key, {}).get(j, np.nan) for j in joints]
            mean = methods[m].get(mean_key)
            ax.bar(x + (k - (len(shown) - 1) / 2) * w, v, w, label=f"{m} (mean {mean:.3g})" if mean is not None else m,
                   color=STYLE.get(m, {}).get("color"))
        ax.set_xticks(x, joints, rotation=60, ha="right", fontsize=8)
        ax.set_ylabel("cm")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(title, fontsize=9)
    return _save(fig, out / "eval-per-joint-error.png", f"Per-joint error against the copy reference, mean over (clip, target) pairs; {_model_note(model)}", dpi=100)


def self_contact(per_target: dict, model: dict | None, out: Path) -> Path:
    targets = list(per_target)
    shown = _methods({m: 1 for t in targets for m in per_target[t]})
    panels = [("self_penetration_cm", "self-penetration, mean over frames of the deepest overlap", "cm"),
              ("self_penetration_max_cm", "self-penetration, largest frame", "cm"),
              ("hand_contact_err", "hand-contact error over the source's hand contacts", "hip heights")]
    fig, axes = plt.subplots(1, len(panels), figsize=(max(10.0, 2.0 * len(targets) + 6), 4.2), squeeze=False)
    w = 0.8 / max(1, len(shown))
    x = np.arange(len(targets))
    for ax, (key, title, unit) in zip(axes[0], panels):
        for k, m in enumerate(shown):
            v = [per_target[t].get(m, {}).get(key) for t in targets]
            ax.bar(x + (k - (len(shown) - 1) / 2) * w, [np.nan if a is None else a for a in v], w, label=m,
                   color=STYLE.get(m, {}).get("color"))
        ax.set_xticks(x, [t.removeprefix("preset:") for t in targets], rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(unit)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(title, fontsize=9)
    return _save(fig, out / "eval-self-contact.png", f"Self-contact per target, over clips; {_model_note(model)}", dpi=100)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="<report>.plots.json written by npm run evaluate")
    ap.add_argument("--out-dir", type=Path, default=Path("docs"))
    args = ap.parse_args(argv)
    data = json.loads(args.data.read_text())
    args.out_dir.mkdir(parents=True, exist_ok=True)
    model = data.get("model")
    written = []
    if data.get("plots"):
        written.append(root_trajectories(data["plots"], model, args.out_dir))
        written.append(foot_height(data["plots"], model, args.out_dir))
    if data.get("methods"):
        written.append(per_joint(data["methods"], model, args.out_dir))
    if data.get("per_target"):
        written.append(self_contact(data["per_target"], model, args.out_dir))
    for p in written:
        print(f"plots: wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
