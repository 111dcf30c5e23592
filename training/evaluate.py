"""`python -m training evaluate`: the evaluation protocol of docs/ARCHITECTURE.md on the validation split, for the network
and for the copy baseline side by side (definitions in training/metrics.py).

Network: ``--checkpoint PATH`` (torch, training/model.py ``load_generator``) or ``--model DIR`` (an exported
bundle: onnxruntime on model.onnx with model.json's normalisation). Inference is windowed: the clip is
edge-padded with its first/last frame (``pad`` = 40 frames each side for the centred model), cut into windows
of ``--window`` output frames each fed with its context, and the stitched output equals whole-clip inference.

What is evaluated (the split is the model's training config ``data.split``, training/data.py ``split_clips``):
- sources, "seen motion": the first ``--seen-frames`` (600) frames of every training segment;
- sources, "unseen motion": the validation segments (held-back tails, whole held-out clips), the clips of the
  unseen skeletons, and every prepared clip in ``<data>/eval/`` (clips fetched only for evaluation, e.g.
  Boxing_Toes.bvh);
- targets, "seen skeleton": every distinct training skeleton other than the source's own;
- targets, "unseen skeleton": the unseen skeletons (e.g. the Rigify rig of test3.bvh) and ``--proportion-targets``
  (2) fixed proportion changes of the training skeletons outside the training range (seeded);
- per (source, target): MSE_h short/long against the copy reference, foot skate, cycle error A -> B -> A,
  smoothness; per source: the uniform-scale error for s in 0.5, 0.8, 1.25, 1.5.
JSON to ``--out`` (default: print only) and a markdown table on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import metrics as M
from .contract import PARENTS
from .geometry.fk import forward_kinematics_np
from .geometry.height import height_np, hip_height_np, root_scale_np
from .geometry.quaternion import qnormalize_np, standardize_quaternion_np
from .normalisation import clip_limits

REPO = Path(__file__).resolve().parent.parent
DEFAULT_DATA = REPO / "training" / "data" / "prepared"


# ------------------------------------------------------------------------------------------------ runners


class _Runner:
    """A generator: normalised, padded ``(1, T + pad_left + pad_right, 223)`` -> ``(1, T, 91)``."""

    pad_left: int  # input frames before / after the outputs: the model's (receptive field - 1) split
    pad_right: int
    mean: np.ndarray
    std: np.ndarray
    #: per-channel clamp limits of the normalised input (training/features.py ``clip_limits``)
    clip: np.ndarray | None = None
    fps: float = 30.0
    config: dict = {}
    name = "network"
    #: The root length scale L (training/geometry/height.py ``root_scale``: ``"hip"`` or ``"height"``).
    root_norm: str = "height"
    #: Self-referenced (model.self_reference / model.json selfReference): ``_run`` takes the reference target too.
    self_reference: bool = False

    def _run(self, x: np.ndarray, s_ref: np.ndarray | None) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def infer(self, features: np.ndarray, window: int = 2048, s_ref: np.ndarray | None = None) -> np.ndarray:
        """features ``(T, 223)`` (un-normalised) -> raw outputs ``(T, 91)`` (float64); ``s_ref`` ``(66,)`` cm, the
        reference target of a self-referenced model (training/features.py ``reference_offsets``)."""
        if self.self_reference and s_ref is None:
            raise ValueError(f"{self.name} is self-referenced: infer needs s_ref")
        ref = None if s_ref is None else np.asarray(s_ref, np.float32).reshape(1, -1)
        x = (features - self.mean) / self.std
        if self.clip is not None:
            x = np.clip(x, -self.clip, self.clip)
        x = x.astype(np.float32)
        T = x.shape[0]
        xp = np.concatenate([np.repeat(x[:1], self.pad_left, 0), x, np.repeat(x[-1:], self.pad_right, 0)], 0)
        out = []
        for a in range(0, T, window):
            b = min(a + window, T)
            chunk = xp[a : b + self.pad_left + self.pad_right][None]
            out.append(np.asarray(self._run(chunk, ref))[0])
        return np.concatenate(out, 0).astype(np.float64)


class TorchRunner(_Runner):
    """The generator of a training checkpoint, run with torch (float32, CPU) and the checkpoint's normalisation."""

    def __init__(self, checkpoint: str | Path):
        import torch

        from .model import load_generator

        gen, config, norm = load_generator(checkpoint)
        self.torch = torch
        self.gen = gen.eval().float()
        self.config = config
        self.mean = np.asarray(norm["mean"], np.float64)
        self.std = np.asarray(norm["std"], np.float64)
        self.clip = clip_limits()
        self.pad_left, self.pad_right = int(gen.pad_left), int(gen.pad_right)
        self.fps = float(config.get("fps", config.get("data", {}).get("fps", 30.0)) or 30.0)
        self.root_norm = str(config.get("model", {}).get("root_norm", "height"))
        self.name = f"checkpoint {Path(checkpoint).name}"
        self.steps = int((config.get("_checkpoint") or {}).get("step", 0)) or None
        self.self_reference = bool(getattr(gen, "self_reference", False))

    def _run(self, x, s_ref):
        xt = self.torch.from_numpy(x)
        with self.torch.no_grad():
            if not self.self_reference:
                return self.gen(xt).numpy()
            from .features import SLICES

            sl = SLICES["s"]
            z = (s_ref.astype(np.float64) - self.mean[sl]) / self.std[sl]
            z = np.clip(z, -self.clip[sl], self.clip[sl])
            x_ref = x.copy()
            x_ref[..., sl] = z.astype(np.float32)[:, None, :]
            return self.gen(xt, self.torch.from_numpy(x_ref)).numpy()


class OnnxRunner(_Runner):
    """An exported bundle's model.onnx, run with onnxruntime (CPU) and model.json's normalisation and clamp."""

    def __init__(self, model_dir: str | Path):
        import onnxruntime as ort

        d = Path(model_dir)
        self.meta = json.loads((d / "model.json").read_text())
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(os.environ.get("TDCN_THREADS", "1"))
        so.inter_op_num_threads = 1
        self.sess = ort.InferenceSession(str(d / self.meta["onnx"]["file"]), so, providers=["CPUExecutionProvider"])
        self.input = self.meta["onnx"]["input"]
        self.output = self.meta["onnx"]["output"]
        self.mean = np.asarray(self.meta["normalisation"]["mean"], np.float64)
        self.std = np.asarray(self.meta["normalisation"]["std"], np.float64)
        c = self.meta["normalisation"].get("clip")
        self.clip = clip_limits(clipped=tuple(c["blocks"]), limit=float(c["limit"])) if c else None
        self.pad_left = int(self.meta.get("padLeft", self.meta["pad"]))
        self.pad_right = int(self.meta.get("padRight", self.meta["pad"]))
        self.fps = float(self.meta["fps"])
        self.config = self.meta.get("training", {}).get("config", {}) or {}
        self.root_norm = str(self.meta.get("rootNormalisation", "height"))
        self.name = f"model {d.name}"
        self.steps = (self.meta.get("training") or {}).get("steps")
        self.self_reference = bool(self.meta.get("selfReference", False))
        self.ref_input = self.meta["onnx"].get("referenceInput", "s_ref")

    def _run(self, x, s_ref):
        feed = {self.input: x}
        if self.self_reference:
            feed[self.ref_input] = s_ref
        return self.sess.run([self.output], feed)[0]


# ------------------------------------------------------------------------------------------------ retarget


def network_retarget(runner: _Runner, rotations, root, off_a, off_b, window: int = 2048):
    """Source clip on ``off_a`` -> ``(rotations (T, 22, 4), root (T, 3))`` on ``off_b`` (float64)."""
    feats = M.input_features(rotations, root, off_a, off_b, root_norm=runner.root_norm)
    s_ref = None
    if runner.self_reference:
        import torch

        from .features import reference_offsets

        f64 = lambda o: torch.as_tensor(np.asarray(o, np.float64))  # noqa: E731
        s_ref = reference_offsets(f64(off_a), f64(off_b), runner.root_norm).numpy().reshape(-1)
    y = runner.infer(feats, window, s_ref)
    T = y.shape[0]
    q = standardize_quaternion_np(qnormalize_np(y[:, :88].reshape(T, 22, 4)))
    r = y[:, 88:91] * root_scale_np(off_b, runner.root_norm) + M.origin_of(root)
    return q, r


def evaluate_pair(runner, rot, root, off_a, off_b, fps: float, window: int = 2048) -> dict:
    """All per-pair metrics, network (when ``runner`` is given) and copy: rot ``(F, 22, 4)``, root ``(F, 3)`` cm
    of the source on off_a ``(22, 3)`` cm, retargeted onto off_b ``(22, 3)`` cm."""
    H_a, H_b = height_np(off_a), height_np(off_b)
    pos_a = forward_kinematics_np(PARENTS, off_a, rot, root)[0]
    contacts = M.foot_contacts(pos_a, fps, H_a)
    c_rot, c_root = M.copy_retarget(rot, root, off_a, off_b)
    pos_ref = forward_kinematics_np(PARENTS, off_b, c_rot, c_root)[0]
    res = {"frames": int(rot.shape[0]), "heightSource": H_a, "heightTarget": H_b,
           "sourceSkate": M.foot_skate(pos_a, contacts, fps, H_a)}
    # copy: its own cycle (copy back)
    cc_rot, cc_root = M.copy_retarget(c_rot, c_root, off_b, off_a)
    res["copy"] = {
        "mseShort": 0.0, "mseLong": 0.0,
        "footSkate": M.foot_skate(pos_ref, contacts, fps, H_b),
        "cycle": M.cycle_error(forward_kinematics_np(PARENTS, off_a, cc_rot, cc_root)[0], pos_a, H_a),
        "smoothness": M.smoothness(pos_ref, H_b, pos_a, H_a, fps),
    }
    if runner is not None:
        n_rot, n_root = network_retarget(runner, rot, root, off_a, off_b, window)
        pos_n = forward_kinematics_np(PARENTS, off_b, n_rot, n_root)[0]
        b_rot, b_root = network_retarget(runner, n_rot, n_root, off_b, off_a, window)
        pos_c = forward_kinematics_np(PARENTS, off_a, b_rot, b_root)[0]
        res["network"] = {
            "mseShort": M.mse_h_short(pos_n, pos_ref, H_b),
            "mseLong": M.mse_h(pos_n, pos_ref, H_b),
            "footSkate": M.foot_skate(pos_n, contacts, fps, H_b),
            "cycle": M.cycle_error(pos_c, pos_a, H_a),
            "smoothness": M.smoothness(pos_n, H_b, pos_a, H_a, fps),
        }
    return res


def evaluate_uniform(runner, rot, root, off_a, s: float, window: int = 2048) -> dict:
    """Uniform-scale errors (RMS / H of the target ``s * off_a``) of the copy and the network against the exact
    answer; rot ``(F, 22, 4)``, root ``(F, 3)`` cm, off_a ``(22, 3)`` cm -> ``{"copy": e, "network": e}``."""
    e_rot, e_root, off_s = M.scaled_exact(rot, root, off_a, s)
    pos_e = forward_kinematics_np(PARENTS, off_s, e_rot, e_root)[0]
    H = height_np(off_s)
    c_rot, c_root = M.copy_retarget(rot, root, off_a, off_s)
    out = {"copy": M.uniform_scale_error(forward_kinematics_np(PARENTS, off_s, c_rot, c_root)[0], pos_e, H)}
    if runner is not None:
        n_rot, n_root = network_retarget(runner, rot, root, off_a, off_s, window)
        out["network"] = M.uniform_scale_error(forward_kinematics_np(PARENTS, off_s, n_rot, n_root)[0], pos_e, H)
    return out


# ------------------------------------------------------------------------------------------------ the set


def _same_skeleton(a, b) -> bool:
    return a.shape == b.shape and np.allclose(a, b, atol=1e-4)


def build_evaluation_set(data_dir: Path, config: dict, fps: float, seen_frames: int = 600,
                         proportion_targets: int = 2, max_frames: int | None = None, seed: int = 1234):
    """-> (sources, targets): sources ``[{name, motion, rotations, root, offsets}]``, targets
    ``[{name, skeleton, offsets}]`` with ``motion``/``skeleton`` in {"seen", "unseen"}."""
    from .data import _distinct, _merged, load_clips, load_data_clips, proportion_change, split_clips

    dcfg = _merged(config.get("data") or {})  # the training code's merge of the data config over its defaults
    prop = dcfg["proportion"]
    clips = load_data_clips(str(data_dir), dcfg, fps)
    if not clips:
        raise FileNotFoundError(f"no prepared clips (*.npz) in {data_dir} (run `python -m training prepare`)")
    splits = split_clips(clips, dcfg["split"])
    extra = load_clips(str(data_dir / "eval"), fps) if (data_dir / "eval").is_dir() else []

    def cap(n):
        return n if max_frames is None else min(n, max_frames)

    sources = []
    for seg in splits["train"]:
        n = cap(min(seen_frames, seg.frames))
        sources.append(("seen", f"{seg.clip.source}[{seg.start}:{seg.start + n}]", seg.clip, seg.start, seg.start + n))
    for seg in splits["val"] + splits["unseen_skeleton"]:
        n = cap(seg.frames)
        sources.append(("unseen", f"{seg.clip.source}[{seg.start}:{seg.start + n}]", seg.clip, seg.start, seg.start + n))
    for c in extra:
        n = cap(c.frames)
        sources.append(("unseen", f"{c.source}[0:{n}] (eval)", c, 0, n))
    src = []
    for motion, name, clip, a, b in sources:
        if b - a < 3:
            continue
        src.append({"name": name, "motion": motion, "rotations": clip.rotations[a:b].astype(np.float64),
                    "root": clip.root[a:b].astype(np.float64), "offsets": clip.offsets.astype(np.float64),
                    "source": clip.source})
    train_sk = _distinct([s.clip.offsets for s in splits["train"]])
    names = {}
    for s in splits["train"]:
        for k, o in enumerate(train_sk):
            if _same_skeleton(o, s.clip.offsets):
                names.setdefault(k, s.clip.source)
    targets = [{"name": f"skeleton of {names.get(k, k)}", "skeleton": "seen", "offsets": o.astype(np.float64)}
               for k, o in enumerate(train_sk)]
    for s in splits["unseen_skeleton"]:
        if not any(_same_skeleton(t["offsets"], s.clip.offsets) for t in targets):
            targets.append({"name": f"skeleton of {s.clip.source}", "skeleton": "unseen",
                            "offsets": s.clip.offsets.astype(np.float64)})
    rng = np.random.default_rng(seed)
    lo, hi = dcfg.get("val_proportion_range", [0.6, 1.6])
    for k in range(proportion_targets if train_sk else 0):
        base = train_sk[k % len(train_sk)]
        off = proportion_change(base, rng, lo, hi, exclude=tuple(prop["range"]))
        targets.append({"name": f"proportions {k} (outside {prop['range']}) of {names.get(k % len(train_sk))}",
                        "skeleton": "unseen", "offsets": off.astype(np.float64)})
    return src, targets


def _mean(values):
    v = [x for x in values if x is not None and isinstance(x, (int, float)) and math.isfinite(x)]
    return float(np.mean(v)) if v else float("nan")


def summarise(pairs: list[dict], uniform: list[dict], has_network: bool) -> dict:
    """Means of the per-pair metrics per (motion, skeleton) scenario and over all pairs, and of the uniform-scale
    errors per scale (foot skate only over pairs with contacts)."""
    scen = {}
    keys = sorted({(p["motion"], p["skeleton"]) for p in pairs})
    for m, s in keys + [("all", "all")]:
        sel = [p for p in pairs if (m == "all" or p["motion"] == m) and (s == "all" or p["skeleton"] == s)]
        if not sel:
            continue
        entry = {"pairs": len(sel), "frames": int(sum(p["frames"] for p in sel))}
        for who in (["network"] if has_network else []) + ["copy"]:
            entry[who] = {
                "mseShort": _mean([p[who]["mseShort"] for p in sel]),
                "mseLong": _mean([p[who]["mseLong"] for p in sel]),
                "footSkateCmPerSecond": _mean([p[who]["footSkate"]["cmPerSecond"] for p in sel if p[who]["footSkate"]["contactFrames"]]),
                "footSkateHeightsPerSecond": _mean([p[who]["footSkate"]["heightsPerSecond"] for p in sel if p[who]["footSkate"]["contactFrames"]]),
                "cycle": _mean([p[who]["cycle"] for p in sel]),
                "smoothness": _mean([p[who]["smoothness"] for p in sel]),
            }
        entry["sourceSkateCmPerSecond"] = _mean([p["sourceSkate"]["cmPerSecond"] for p in sel if p["sourceSkate"]["contactFrames"]])
        scen[f"{m} motion / {s} skeleton" if m != "all" else "all"] = entry
    uni = {}
    for s in M.UNIFORM_SCALES:
        sel = [u for u in uniform if u["scale"] == s]
        if sel:
            uni[str(s)] = {who: _mean([u[who] for u in sel]) for who in (["network"] if has_network else []) + ["copy"]}
    return {"scenarios": scen, "uniformScale": uni}


def run_evaluation(runner, data_dir: Path, config: dict, fps: float, window: int = 2048, seen_frames: int = 600,
                   proportion_targets: int = 2, max_frames: int | None = None, progress: bool = True) -> dict:
    """The evaluation report (the module doc): every (source, target) pair and uniform scale of the prepared
    clips in ``data_dir`` under ``config``'s split; ``runner`` None evaluates the copy alone."""
    sources, targets = build_evaluation_set(Path(data_dir), config, fps, seen_frames, proportion_targets, max_frames)
    pairs, uniform = [], []
    t0 = time.time()
    for i, s in enumerate(sources):
        for t in targets:
            if _same_skeleton(t["offsets"], s["offsets"]):
                continue
            r = evaluate_pair(runner, s["rotations"], s["root"], s["offsets"], t["offsets"], fps, window)
            pairs.append({"source": s["name"], "target": t["name"], "motion": s["motion"], "skeleton": t["skeleton"], **r})
        for sc in M.UNIFORM_SCALES:
            u = evaluate_uniform(runner, s["rotations"], s["root"], s["offsets"], sc, window)
            uniform.append({"source": s["name"], "scale": sc, **u})
        if progress:
            print(f"  [{i + 1}/{len(sources)}] {s['name']} ({s['motion']} motion, {s['rotations'].shape[0]} frames) "
                  f"{time.time() - t0:.1f} s", file=sys.stderr, flush=True)
    summary = summarise(pairs, uniform, runner is not None)
    return {
        "format": "tdcn-retarget-evaluation", "formatVersion": 1,
        "model": getattr(runner, "name", None) if runner is not None else None,
        "steps": getattr(runner, "steps", None) if runner is not None else None,
        "fps": fps, "definitions": M.definitions(),
        "contact": {"speedHeightsPerSecond": M.CONTACT_SPEED, "heightFraction": M.CONTACT_HEIGHT},
        "split": (config.get("data") or {}).get("split"),
        "sources": [{"name": s["name"], "motion": s["motion"], "frames": int(s["rotations"].shape[0])} for s in sources],
        "targets": [{"name": t["name"], "skeleton": t["skeleton"], "height": height_np(t["offsets"]),
                     "hipHeight": hip_height_np(t["offsets"])} for t in targets],
        "summary": summary, "pairs": pairs, "uniform": uniform,
        "seconds": round(time.time() - t0, 1),
    }


def _f(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def markdown(report: dict) -> str:
    """The report's summary as markdown tables (scenarios, uniform scales) with the contact definition."""
    s = report["summary"]
    has_net = any("network" in v for v in s["scenarios"].values())
    lines = [
        "| scenario | pairs | MSE_h short | MSE_h long | foot skate cm/s (net / copy / source) | cycle (net / copy) | smoothness (net / copy) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, e in s["scenarios"].items():
        n = e.get("network", {})
        c = e["copy"]
        lines.append(
            f"| {name} | {e['pairs']} | {_f(n.get('mseShort')) if has_net else '-'} | {_f(n.get('mseLong')) if has_net else '-'} "
            f"| {_f(n.get('footSkateCmPerSecond'))} / {_f(c['footSkateCmPerSecond'])} / {_f(e['sourceSkateCmPerSecond'])} "
            f"| {_f(n.get('cycle'))} / {_f(c['cycle'])} | {_f(n.get('smoothness'))} / {_f(c['smoothness'])} |"
        )
    lines += ["", "| uniform scale s | network RMS / H | copy RMS / H |", "|---|---|---|"]
    for sc, e in s["uniformScale"].items():
        lines.append(f"| {sc} | {_f(e.get('network'))} | {_f(e['copy'])} |")
    lines += ["", f"MSE_h in cm against the copy reference (copy = 0 by definition); cycle = RMS / H(A) of A -> B -> A; "
              f"foot contact: speed < {M.CONTACT_SPEED} H/s and within {M.CONTACT_HEIGHT} H of the joint's floor "
              f"({M.FLOOR_PERCENTILE:.0%} percentile)."]
    return "\n".join(lines)


def main_evaluate(argv: list[str] | None = None) -> int:
    """``python -m training evaluate``; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m training evaluate", description="Evaluation protocol: network vs copy baseline.")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--checkpoint", type=Path, help="a training checkpoint (torch)")
    g.add_argument("--model", type=Path, help="an exported model folder with model.onnx and model.json (onnxruntime)")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="prepared data (default: training/data/prepared)")
    ap.add_argument("--out", type=Path, default=None, help="write the JSON report here")
    ap.add_argument("--window", type=int, default=2048, help="output frames per inference window (default 2048)")
    ap.add_argument("--seen-frames", type=int, default=600, help="frames taken from each training segment (default 600)")
    ap.add_argument("--proportion-targets", type=int, default=2, help="out-of-range proportion targets (default 2)")
    ap.add_argument("--max-frames", type=int, default=None, help="cap every source clip at this many frames")
    ap.add_argument("--copy-only", action="store_true", help="evaluate the copy baseline only (no network)")
    ap.add_argument("--threads", type=int, default=1, help="torch/onnxruntime threads (default 1)")
    args = ap.parse_args(argv)
    os.environ.setdefault("TDCN_THREADS", str(args.threads))
    if not (args.checkpoint or args.model or args.copy_only):
        ap.error("give --checkpoint PATH or --model DIR (or --copy-only)")
    runner = None
    config: dict = {}
    fps = 30.0
    try:
        if args.checkpoint:
            import torch

            torch.set_num_threads(args.threads)
            runner = TorchRunner(args.checkpoint)
        elif args.model:
            runner = OnnxRunner(args.model)
    except (OSError, KeyError, RuntimeError, ValueError) as e:
        print(f"evaluate: cannot load the model: {e}", file=sys.stderr)
        return 1
    if runner is not None:
        config, fps = runner.config, runner.fps
    try:
        report = run_evaluation(runner, args.data, config, fps, args.window, args.seen_frames,
                                args.proportion_targets, args.max_frames)
    except FileNotFoundError as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 1
    report = M.nan_to_none(report)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=1) + "\n")
    print(markdown(report))
    if args.out:
        print(f"\nevaluate: {len(report['pairs'])} pairs, {len(report['uniform'])} uniform-scale runs -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main_evaluate())
