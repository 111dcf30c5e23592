"""`python -m training export`: a training checkpoint -> `public/models/<name>/` (model.onnx, model.json,
MODEL_CARD.md, loss_curve.png).

The ONNX graph (docs/ARCHITECTURE.md, "Network features"): input `x` `[N, T + pad_left + pad_right, 223]`
float32 (normalised, edge-padded), output `y` `[N, T, 91]` float32, dynamic N and T, opset 17. BatchNorm is
folded into the convolutions and dropout removed (training/model.py `export_generator`); the traced module slices
its residuals with constant (negative) indices, so the graph has no Shape/Gather int64 arithmetic; every Conv has
explicit `pads` (zero: valid convolutions). Before anything is written, onnxruntime is checked against torch to
1e-5 on random inputs of two lengths and two batch sizes.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .metrics import nan_to_none

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "public" / "models"
DEFAULT_SOURCES = REPO / ".cache" / "data" / "SOURCES.json"
DEFAULT_PREPARED = REPO / "training" / "data" / "prepared"
OPSET = 17
PARITY_TOL = 1e-5


class ExportError(RuntimeError):
    pass


# ------------------------------------------------------------------------------------------ the traced graph


def _graph_module(folded):
    """A module computing ``folded(x)`` with constant slice indices (no int64 shape arithmetic in the graph).

    Falls back to ``folded`` itself when its structure is not the TemporalConvNet of training/model.py.
    """
    import torch
    import torch.nn as nn

    needed = ("expand", "blocks", "extra", "head")
    if not all(hasattr(folded, a) for a in needed):
        return folded

    class Graph(nn.Module):
        def __init__(self, g):
            super().__init__()
            self.expand, self.blocks, self.extra, self.head = g.expand, g.blocks, g.extra, g.head
            self.causal = bool(getattr(g, "causal", False))
            self.input_skip = bool(getattr(g, "input_skip", False))
            self.pl, self.pr = int(g.pad_left), int(g.pad_right)  # the model's own receptive field
            if self.input_skip:
                from .features import SLICES

                qs, rs = SLICES["q"], SLICES["r"]
                self.register_buffer("q_std", g.in_std[qs].clone())
                self.register_buffer("q_mean", g.in_mean[qs].clone())
                self.register_buffer("r_std", g.in_std[rs].clone())
                self.register_buffer("r_mean", g.in_mean[rs].clone())
                self.qs, self.rs = qs, rs

        def forward(self, x):
            h = x.transpose(1, 2)
            h = self.expand(h)
            for b in self.blocks:
                s = b.dilated.shrink
                if s == 0:
                    res = h
                elif self.causal:
                    res = h[:, :, s:]
                else:
                    res = h[:, :, s // 2 : -(s // 2)]
                h = res + b.pointwise(b.dilated(h))
            y = self.head(self.extra(h)).transpose(1, 2)
            if self.input_skip:
                xc = x[:, self.pl : -self.pr, :] if self.pr > 0 else x[:, self.pl :, :]
                q = xc[..., self.qs] * self.q_std + self.q_mean
                r = xc[..., self.rs] * self.r_std + self.r_mean
                y = y + torch.cat((q, r), dim=-1)
            return y

    return Graph(folded).eval()


def export_onnx(generator, path: Path, opset: int = OPSET, lengths=(1, 37), batches=(1, 3), seed: int = 0) -> dict:
    """Fold, trace and export ``generator`` to ``path``; check onnxruntime against torch. Returns the check report.

    Raises ExportError when the parity check fails (the file is then removed).
    """
    import onnx
    import onnxruntime as ort
    import torch

    from .model import export_generator

    gen = generator.eval().float().cpu()
    folded = export_generator(gen)
    graph = _graph_module(folded).eval()
    pl, pr = int(gen.pad_left), int(gen.pad_right)
    C = int(gen.expand.conv.in_channels) if hasattr(gen, "expand") else 223
    g = torch.Generator().manual_seed(seed)
    inputs = [torch.randn(n, t + pl + pr, C, generator=g) for n, t in zip(batches, lengths)]
    with torch.no_grad():
        ref = [gen(x).numpy() for x in inputs]
        fold_err = max(float(np.abs(graph(x).numpy() - r).max()) for x, r in zip(inputs, ref))
    scale = max(1.0, max(float(np.abs(r).max()) for r in ref))
    if fold_err > 1e-4 * scale:
        raise ExportError(f"the folded export module differs from the generator by {fold_err:.3g}")
    path.parent.mkdir(parents=True, exist_ok=True)
    dummy = torch.randn(1, 16 + pl + pr, C, generator=g)
    kwargs = dict(
        input_names=["x"], output_names=["y"],
        dynamic_axes={"x": {0: "N", 1: "T_padded"}, "y": {0: "N", 1: "T"}},
        opset_version=opset, do_constant_folding=True,
    )
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the TorchScript exporter: a clean graph here
        try:
            torch.onnx.export(graph, (dummy,), str(path), dynamo=False, **kwargs)
        except TypeError:  # older torch without the dynamo argument
            torch.onnx.export(graph, (dummy,), str(path), **kwargs)
    model = onnx.load(str(path))
    onnx.checker.check_model(model)
    ops = sorted({n.op_type for n in model.graph.node})
    for n in model.graph.node:
        if n.op_type == "Conv":
            attrs = {a.name: a for a in n.attribute}
            if "pads" not in attrs:
                pads = onnx.helper.make_attribute("pads", [0, 0])
                n.attribute.append(pads)
            elif "auto_pad" in attrs and attrs["auto_pad"].s not in (b"", b"NOTSET"):
                raise ExportError("a Conv uses auto_pad; pads must be explicit")
    onnx.save(model, str(path))
    so = ort.SessionOptions()
    so.intra_op_num_threads = 1
    so.inter_op_num_threads = 1
    sess = ort.InferenceSession(str(path), so, providers=["CPUExecutionProvider"])
    errs = []
    for x, r in zip(inputs, ref):
        y = sess.run(["y"], {"x": x.numpy()})[0]
        if y.shape != r.shape:
            path.unlink(missing_ok=True)
            raise ExportError(f"onnxruntime output shape {y.shape} != torch {r.shape}")
        errs.append(float(np.abs(y - r).max()))
    err = max(errs)
    if err > PARITY_TOL * scale:
        path.unlink(missing_ok=True)
        raise ExportError(f"onnxruntime differs from torch by {err:.3g} (tolerance {PARITY_TOL} x {scale:.3g})")
    shape_ops = [o for o in ops if o in ("Shape", "Gather", "Range", "ConstantOfShape", "Expand")]
    return {
        "maxAbsDiff": err, "lengths": list(lengths), "batches": list(batches), "outputScale": scale,
        "ops": ops, "shapeOps": shape_ops, "foldError": fold_err, "padLeft": pl, "padRight": pr,
    }


# ------------------------------------------------------------------------------------------------ metadata


def git_version() -> str:
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=10)
        sha = r.stdout.strip()
        return sha if r.returncode == 0 and sha else "unknown"
    except Exception:
        return "unknown"


from .fetch import sha256_of as _sha256  # noqa: E402  (one implementation of the file hash)


def training_data(config: dict, prepared: Path, sources_path: Path, data_dir: Path | None = None) -> list[dict]:
    """Training files with sha256, licence and role (from the prepared index.json and SOURCES.json)."""
    sources = {}
    if sources_path and Path(sources_path).is_file():
        for e in json.loads(Path(sources_path).read_text()).get("files", []):
            sources[e["file"].lower()] = e
    names: list[str] = []
    idx = Path(prepared) / "index.json"
    if idx.is_file():
        doc = json.loads(idx.read_text())
        for e in doc.get("files", {}).values():
            if e.get("status") == "ok" and e.get("use", "train") == "train":
                names.append(e["source"])
    if not names:
        names = [e["file"] for e in sources.values() if e.get("use", "train") == "train"]
    split = (config.get("data") or {}).get("split") or {}
    include = (config.get("data") or {}).get("include")

    def hit(name: str, patterns) -> bool:  # the rule of data.split_clips: exact names, stems or globs
        key, stem = name.lower(), Path(name).stem.lower()
        return any(fnmatch.fnmatchcase(key, p.lower()) or Path(p).stem.lower() == stem for p in patterns)

    tail = {k.lower(): v for k, v in (split.get("val_tail") or {}).items()}
    whole = list(split.get("val_whole") or [])
    unseen = list(split.get("unseen_skeleton") or [])
    out = []
    for n in names:
        key = n.lower()
        if include and not hit(n, include):
            continue
        e = sources.get(key, {})
        role = "training"
        if hit(n, unseen):
            role = "validation (unseen skeleton; not trained on)"
        elif hit(n, whole):
            role = "validation (unseen motion; not trained on)"
        elif key in tail:
            role = f"training, last {tail[key]:.0%} held back for validation"
        sha = e.get("sha256")
        if sha is None and data_dir is not None and (Path(data_dir) / n).is_file():
            sha = _sha256(Path(data_dir) / n)
        out.append({"file": n, "sha256": sha, "licence": e.get("licence", "unknown (not in SOURCES.json)"),
                    "dataset": e.get("dataset"), "role": role})
    return out


def training_log_summary(run_dir: Path | None, up_to_step: int | None = None) -> dict:
    """Steps and step time from ``log.jsonl`` next to the checkpoint, counting only the lines up to
    ``up_to_step`` (a snapshot of a run that trained on has a longer log than its own history)."""
    if run_dir is None or not (run_dir / "log.jsonl").is_file():
        return {}
    steps, secs, last, last_val = 0, 0.0, None, None
    with open(run_dir / "log.jsonl", encoding="utf-8") as f:
        for line in f:
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue
            if up_to_step is not None and int(r.get("step", 0)) > up_to_step:
                continue
            if r.get("split") == "val":
                last_val = r
                continue
            steps = max(steps, int(r.get("step", 0)))
            secs += float(r.get("sec", 0.0))
            last = r
    return {"loggedSteps": steps, "stepSeconds": round(secs, 1), "lastTrain": last, "lastVal": last_val}


def normalisation_rule(fraction: float, typical_min: float, limit: float, blocks) -> dict:
    """model.json's record of the std floor and the clamp (training/normalisation.py), read by the library."""
    return {
        "stdFloor": {"fraction": fraction, "of": f"the median std of the channel's input block over the block's "
                     f"channels with std >= {typical_min} x the block's largest"},
        "clip": {"limit": limit, "blocks": list(blocks)},
    }


def build_model_json(name: str, gen, config: dict, norm: dict, check: dict, data: list[dict], steps: int,
                     metrics: dict | None, log: dict) -> dict:
    from .features import INPUT_BLOCKS, OUTPUT_BLOCKS
    from .skeleton import CANONICAL, JOINTS, PARENTS

    pl, pr = check["padLeft"], check["padRight"]
    from .normalisation import CLIP_BLOCKS, CLIP_LIMIT, STD_FLOOR_FRACTION, STD_TYPICAL_MIN, floor_std

    std = floor_std(np.asarray(norm["std"], np.float64))  # load_generator floored it already: idempotent
    cfg = {k: v for k, v in config.items() if not k.startswith("_")}
    doc = {
        "format": "tdcn-retarget-model",
        "formatVersion": 1,
        "name": name,
        "joints": list(JOINTS),
        "parents": list(PARENTS),
        "fps": float(config.get("fps", 30)),
        "receptiveField": int(gen.receptive_field()) if hasattr(gen, "receptive_field") else pl + pr + 1,
        "pad": int(max(pl, pr)) if pl == pr else int(pl),
        "padLeft": int(pl),
        "padRight": int(pr),
        "causal": bool(getattr(gen, "causal", False)),
        "rootNormalisation": str(config.get("model", {}).get("root_norm", "height")),
        "inputBlocks": [{"name": n, "size": int(s)} for n, s in INPUT_BLOCKS],
        "outputBlocks": [{"name": n, "size": int(s)} for n, s in OUTPUT_BLOCKS],
        "normalisation": {"mean": [float(v) for v in np.asarray(norm["mean"], np.float64)],
                          "std": [float(v) for v in std],
                          **normalisation_rule(STD_FLOOR_FRACTION, STD_TYPICAL_MIN, CLIP_LIMIT, CLIP_BLOCKS)},
        "height": {"joints": list(CANONICAL["heightJoints"]), "definition": "sum of offset lengths"},
        "onnx": {
            "file": "model.onnx", "input": "x", "output": "y", "inputLayout": "NTC", "outputLayout": "NTC",
            "opset": OPSET, "inputShape": ["N", f"T+{pl + pr}", int(sum(s for _, s in INPUT_BLOCKS))],
            "outputShape": ["N", "T", int(sum(s for _, s in OUTPUT_BLOCKS))], "dtype": "float32",
            "parityMaxAbsDiff": check["maxAbsDiff"],
        },
        "training": {
            "data": data,
            "config": cfg,
            "steps": int(steps),
            "codeVersion": git_version(),
            "checkpointCodeVersion": (config.get("_checkpoint") or {}).get("code_version"),
            "normalisedUnderRule": (config.get("_checkpoint") or {}).get("normalisedUnderRule"),
            "stepSeconds": log.get("stepSeconds"),
        },
    }
    if metrics is not None:
        doc["metrics"] = metrics
    return doc


def dumps_compact(obj, indent: int = 1) -> str:
    """JSON with nested containers indented but lists of scalars on one line (model.json stays readable)."""
    pad = " " * indent

    def enc(o, level):
        if isinstance(o, dict):
            if not o:
                return "{}"
            items = [f"{pad * (level + 1)}{json.dumps(str(k))}: {enc(v, level + 1)}" for k, v in o.items()]
            return "{\n" + ",\n".join(items) + "\n" + pad * level + "}"
        if isinstance(o, (list, tuple)):
            if all(not isinstance(v, (dict, list, tuple)) for v in o):
                return "[" + ", ".join(json.dumps(v) for v in o) + "]"
            items = [pad * (level + 1) + enc(v, level + 1) for v in o]
            return "[\n" + ",\n".join(items) + "\n" + pad * level + "]"
        return json.dumps(o)

    return enc(obj, 0)


def _fmt(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _duration(seconds: float) -> str:
    """'3.5 s' below 100 s, else '9090 s (2.52 h)'."""
    return f"{seconds:.1f} s" if seconds < 100 else f"{seconds:.0f} s ({seconds / 3600:.2f} h)"


def _compare(a, b) -> str | None:
    """'lower' / 'higher' / 'equal' for a against b (None when either is missing)."""
    if a is None or b is None:
        return None
    if abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1.0):
        return "equal"
    return "lower" if a < b else "higher"


def summary_paragraph(steps: int, width, metrics: dict, ablation: dict | None) -> list[str]:
    """The card's "In short", written from the numbers so it cannot drift from them: is the network better than
    the copy on foot skate and smoothness (per scenario and overall), and than the ablation when one is given."""
    sc = metrics.get("scenarios") or {}
    names = [n for n in sc if n != "all"]
    skate_better = [n for n in names if (sc[n].get("network", {}).get("footSkateCmPerSecond") or 0)
                    < (sc[n].get("copy", {}).get("footSkateCmPerSecond") or 0)]
    allsc = sc.get("all") or {}
    net, cp = allsc.get("network", {}), allsc.get("copy", {})
    ns, cs = net.get("footSkateCmPerSecond"), cp.get("footSkateCmPerSecond")
    verdict = "lower" if ns is not None and cs is not None and ns < cs else "higher"
    text = (f"In short (written from the table below by the export): after {steps} steps at width {width}, the "
            f"network's foot skate over all pairs is {verdict} than the classical copy's ({_fmt(ns)} vs {_fmt(cs)} "
            f"cm/s; lower in {len(skate_better)} of {len(names)} scenarios) and its output is "
            f"{'smoother' if (net.get('smoothness') or 9) < (cp.get('smoothness') or 0) else 'less smooth'} "
            f"(acceleration ratio {_fmt(net.get('smoothness'))} vs {_fmt(cp.get('smoothness'))}). Its root path "
            "follows the height ratio where the copy uses the hip-height ratio, which is most of the long-clip "
            "MSE_h (measured against the copy).")
    if ablation and (ablation.get("scenarios") or {}).get("all"):
        ab = ablation["scenarios"]["all"].get("network", {})
        parts = []
        for key, label in (("footSkateCmPerSecond", "foot skate"), ("cycle", "cycle error"),
                           ("smoothness", "acceleration ratio")):
            c = _compare(net.get(key), ab.get(key))
            if c:
                parts.append(f"{label} {_fmt(net.get(key))} vs {_fmt(ab.get(key))} ({c})")
        ab_steps = ablation.get("steps")
        budget = (f"trained for the same {steps} steps" if ab_steps == steps else
                  f"trained for {ab_steps} steps" if ab_steps else "its training budget not recorded")
        text += (f" Against the ablation in `{ablation.get('source', 'the ablation JSON')}` ({budget}), network vs "
                 "ablation: " + "; ".join(parts) + ".")
    return [text, ""]


def rule_section(rule: dict, model: str, notes: list[str] | None = None) -> list[str]:
    """The card's shipping-rule section: ``model``'s criteria from a ``scripts/shipping_rule.py --json`` file,
    each with its number, limit and margin, the verdict and the notes (what was tried)."""
    res = (rule.get("results") or {}).get(model)
    if res is None:
        raise ExportError(f"the shipping-rule JSON has no model '{model}' (it has {', '.join(rule.get('results') or {})})")
    lines = ["## The shipping rule (training/README.md)", "",
             f"Measured by `npm run evaluate` on {res.get('clips')} clips not used in training ({res.get('sources')}; "
             f"{res.get('pairs')} clip x target pairs), every target, and checked by `scripts/shipping_rule.py`:", "",
             "| criterion | this model | limit | holds | margin |", "|---|---|---|---|---|"]
    for r in res["criteria"]:
        holds = "not measured" if r["ok"] is None else ("yes" if r["ok"] else "**no**")
        lines.append(f"| {r['criterion']} | {_fmt(r['value'], 4)} | {_fmt(r['limit'], 4)} | {holds} | "
                     f"{_fmt(r['margin'], 3)} |")
    v = rule.get("verdict") or {}
    lines += ["", f"{res['met']} of 6 criteria hold. Verdict of the rule: {v.get('ship')} ships ({v.get('why')}).", ""]
    for n in notes or []:
        lines += [n, ""]
    return lines


def build_model_card(meta: dict, log: dict, metrics: dict | None, has_curve: bool, checkpoint: Path,
                     ablation: dict | None = None, rule: list[str] | None = None) -> str:
    t = meta["training"]
    cfg = t["config"]
    m = cfg.get("model", {})
    tr = cfg.get("train", {})
    lafan = any("CC BY-NC" in (d.get("licence") or "") for d in t["data"])
    lines = [
        f"# Model card: {meta['name']}",
        "",
        "A temporal dilated convolutional network (TDCN) for motion retargeting after Kim, Park, Kwon and Han, "
        "\"Motion Retargetting based on Dilated Convolutions and Skeleton-specific Loss Functions\" (Eurographics 2020), "
        "trained without paired data (adversarial cycle training with skeleton-specific losses).",
        "",
        "## Use and licence",
        "",
    ]
    if lafan:
        lines += [
            "**Non-commercial use only.** The training data include "
            + " and ".join(sorted({"LAFAN1 clips (Ubisoft La Forge, CC BY-NC-ND 4.0)" if "BY-NC-ND" in d["licence"]
                                  else "Bandai Namco Research Motion Dataset clips (CC BY-NC 4.0)"
                                  for d in t["data"] if "CC BY-NC" in (d.get("licence") or "")}))
            + "; these weights are derived from them, so they may be used for non-commercial purposes only. "
            "For other uses take the CMU-only model (public/models/cmu) or retrain on data you may use commercially.",
            "",
        ]
    elif t["data"] and all("commercial use" in (d.get("licence") or "") for d in t["data"]):
        lines += [
            "**Commercial use allowed by its data.** Every training and validation file is CMU Graphics Lab Motion "
            "Capture Database data, free for research and commercial use; CMU asks for this acknowledgement: 'The data "
            "used in this project was obtained from mocap.cs.cmu.edu. The database was created with funding from NSF "
            "EIA-0196217.' The code is MIT.",
            "",
        ]
    lines += [
        "## Training data",
        "",
        "| file | role | licence | sha256 |",
        "|---|---|---|---|",
    ]
    groups: dict = {}
    for d in t["data"]:  # large datasets: one row per (dataset, role); every file is in model.json
        groups.setdefault((d.get("dataset") or d["file"], d["role"], d.get("licence")), []).append(d)
    for (ds, role, lic), ds_files in groups.items():
        if len(ds_files) <= 3:
            for d in ds_files:
                lines.append(f"| {d['file']} | {role} | {lic} | `{(d.get('sha256') or '-')[:16]}...` |")
        else:
            lines.append(f"| {len(ds_files)} files of {ds} | {role} | {lic} | in model.json `training.data` |")
    split = (cfg.get("data") or {}).get("split")
    lines += [
        "",
        f"Validation split (config `data.split`): `{json.dumps(split)}`.",
        "",
        "## Model",
        "",
        f"- generator width {m.get('width')}, dropout {m.get('dropout')}, causal {m.get('causal', False)}, "
        f"input skip {m.get('input_skip', False)}; receptive field {meta['receptiveField']} frames "
        f"({meta['padLeft']} before, {meta['padRight']} after); {meta['fps']:g} fps",
        f"- discriminator width {m.get('disc_width')}, receptive field {m.get('disc_receptive_field')}",
        f"- ONNX: input `x` {meta['onnx']['inputShape']} float32 (normalised with model.json's mean/std, edge-padded), "
        f"output `y` {meta['onnx']['outputShape']}, opset {meta['onnx']['opset']}; onnxruntime vs torch max abs "
        f"difference {meta['onnx']['parityMaxAbsDiff']:.2g} at export",
        f"- input normalisation: every std floored at {meta['normalisation']['stdFloor']['fraction']:g} x {meta['normalisation']['stdFloor']['of']}; "
        f"normalised {', '.join(meta['normalisation']['clip']['blocks'])} clamped to +-{meta['normalisation']['clip']['limit']:g} "
        "(training/normalisation.py)",
        "",
    ]
    trained_under_rule = t.get("normalisedUnderRule")
    if trained_under_rule is not None:
        lines += [
            "## Input normalisation",
            "",
            ("This model was trained with this input-normalisation rule (std floors and the p/s clamp), so training "
             "and export use the same rule." if trained_under_rule else
             "The checkpoint was trained before this rule; its stds were floored at export without retraining."),
            "",
        ]
    lines += [
        "## Training",
        "",
        f"- steps: {t['steps']}; batch {tr.get('batch_size')}; Adam lr {cfg.get('optim', {}).get('lr')}, "
        f"betas {cfg.get('optim', {}).get('betas')}; bf16 {tr.get('bf16')}; seed {cfg.get('seed')}",
        f"- time: {_duration(log['stepSeconds'])} of step compute time (sum over log.jsonl)"
        if log.get("stepSeconds") is not None else "- time: not logged",
        f"- loss weights: `{json.dumps((cfg.get('loss') or {}).get('weights'))}`",
        f"- checkpoint: `{checkpoint.name}`; code version `{t['codeVersion']}`",
    ]
    if log.get("lastTrain"):
        lt = log["lastTrain"]
        lines.append("- last logged training losses: " + ", ".join(
            f"{k} {_fmt(v)}" for k, v in lt.items() if isinstance(v, float) and k not in ("sec",)))
    if has_curve:
        lines += ["", "![loss curves](loss_curve.png)"]
    lines += ["", "## Validation metrics", ""]
    if metrics and metrics.get("scenarios"):
        lines += summary_paragraph(t["steps"], m.get("width"), metrics, ablation)
        if metrics.get("source"):
            lines += [f"Numbers from `python -m training evaluate` in `{metrics['source']}`.", ""]
        lines += [
            "MSE_h (cm) against the copy reference; foot skate in cm/s over the source's contact frames; cycle = RMS world error / H(A) of "
            "A -> B -> A; smoothness = output acceleration / source acceleration (height-normalised). Definitions: "
            "training/metrics.py.",
            "",
            "| scenario | pairs | MSE_h short | MSE_h long | foot skate net / copy | cycle net / copy | smoothness net / copy |",
            "|---|---|---|---|---|---|---|",
        ]
        for name, e in metrics["scenarios"].items():
            n, c = e.get("network", {}), e.get("copy", {})
            lines.append(
                f"| {name} | {e.get('pairs')} | {_fmt(n.get('mseShort'))} | {_fmt(n.get('mseLong'))} | "
                f"{_fmt(n.get('footSkateCmPerSecond'))} / {_fmt(c.get('footSkateCmPerSecond'))} | "
                f"{_fmt(n.get('cycle'))} / {_fmt(c.get('cycle'))} | {_fmt(n.get('smoothness'))} / {_fmt(c.get('smoothness'))} |"
            )
        if metrics.get("uniformScale"):
            lines += ["", "| uniform scale s | network RMS / H | copy RMS / H |", "|---|---|---|"]
            for s, e in metrics["uniformScale"].items():
                lines.append(f"| {s} | {_fmt(e.get('network'))} | {_fmt(e.get('copy'))} |")
    else:
        lines.append("Not measured at export (run `python -m training evaluate --model <dir> --out eval.json`, then "
                     "export again with `--metrics eval.json`).")
    if rule:
        lines += [""] + rule
    lines += [
        "",
        "## Retraining on your own data",
        "",
        "```sh",
        "scripts/setup-python.sh                      # .venv with training/requirements.txt",
        "python -m training fetch                     # or put your own BVH files in a folder",
        "python -m training prepare --data DIR        # any humanoid BVH: mapped, canonicalised, checked, 30 fps",
        "python -m training train --config training/configs/cpu.json --data training/data/prepared --out training/runs/mine",
        "python -m training evaluate --checkpoint training/runs/mine/checkpoint.pt --out eval.json",
        "python -m training export --checkpoint training/runs/mine/checkpoint.pt --name mine --metrics eval.json",
        "```",
        "",
        "Set `data.split` in the config to the validation clips of your data set (by file name). The page and the "
        "library load `public/models/<name>/` (model.json + model.onnx).",
        "",
    ]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------ command


PARITY = {"N": 1, "T": 20, "A": 0.37, "B": 0.11, "C": 0.5, "D": 0.25, "E": 0.013}


def parity_input(N: int, T: int, A: float, B: float, C: float, D: float, E: float, pad_left: int,
                 pad_right: int, channels: int = 223) -> np.ndarray:
    """The deterministic parity input (the same formula as tests/fixtures/make_tiny_model.py), float32
    ``[N, T + pad_left + pad_right, channels]``; the pads are the model's (``gen.pad_left``, model.json)."""
    n = np.arange(N, dtype=np.float64)[:, None, None]
    t = np.arange(T + pad_left + pad_right, dtype=np.float64)[None, :, None]
    c = np.arange(channels, dtype=np.float64)[None, None, :]
    return (np.sin(A * t + B * c + C * n) + D * np.cos(E * t * (np.mod(c, 7) + 1))).astype(np.float32)


def write_parity(gen, dest: Path) -> None:
    """Store the torch output of the (unfolded, eval-mode) generator on the parity input as parity.json, so the
    TypeScript suite can check the shipped ONNX graph under onnxruntime-web against torch."""
    import torch

    pl, pr = int(gen.pad_left), int(gen.pad_right)
    x = parity_input(**PARITY, pad_left=pl, pad_right=pr)
    with torch.no_grad():
        y = gen.eval().float().cpu()(torch.from_numpy(x)).numpy()
    doc = {
        "comment": "x[n,t,c] = sin(A*t + B*c + C*n) + D*cos(E*t*((c mod 7) + 1)) in float64, cast to float32; "
                   "shape [N, T + padLeft + padRight, 223]; y = torch (eval mode, BatchNorm not folded) [N, T, 91].",
        "torch": torch.__version__, "padLeft": pl, "padRight": pr, "input": PARITY,
        "inputShape": list(x.shape), "outputShape": list(y.shape),
        "output": [float(np.float32(v)) for v in y.reshape(-1)],
    }
    (dest / "parity.json").write_text(json.dumps(doc, separators=(",", ":")) + "\n")


def load_metrics(path: Path | None) -> dict | None:
    """The summary of a `python -m training evaluate --out` JSON, with its definitions and file name."""
    if path is None:
        return None
    ev = json.loads(Path(path).read_text())
    metrics = ev.get("summary", ev)
    if isinstance(metrics, dict):
        metrics = {**metrics, "definitions": ev.get("definitions"), "source": Path(path).as_posix(),
                   "steps": ev.get("steps")}
    return metrics


def copy_log_until(src: Path, dst: Path, steps: int | None) -> None:
    """Copy a run's log.jsonl keeping the lines of steps <= `steps` (all when falsy); unreadable lines are dropped."""
    with open(src, encoding="utf-8") as fin, open(dst, "w", encoding="utf-8") as fout:
        for line in fin:
            try:
                if not steps or int(json.loads(line).get("step", 0)) <= steps:
                    fout.write(line)
            except json.JSONDecodeError:
                continue


def export_model(checkpoint: Path, name: str, out: Path = DEFAULT_OUT, metrics_path: Path | None = None,
                 sources: Path = DEFAULT_SOURCES, prepared: Path = DEFAULT_PREPARED, quiet: bool = False,
                 ablation_path: Path | None = None, rule_path: Path | None = None, rule_model: str | None = None,
                 notes: list[str] | None = None) -> Path:
    from .model import load_generator

    checkpoint = Path(checkpoint)
    gen, config, norm = load_generator(checkpoint)
    try:
        import torch

        ck = torch.load(str(checkpoint), map_location="cpu", weights_only=False)
        config["_checkpoint"] = {**config.get("_checkpoint", {}), "code_version": ck.get("code_version")}
        raw = (ck.get("normalisation") or {}).get("std")
        if raw is not None:
            from .normalisation import floor_std

            raw = np.asarray(raw, np.float64)
            config["_checkpoint"]["normalisedUnderRule"] = bool(np.allclose(floor_std(raw), raw, rtol=1e-6, atol=0))
        data_dir = ck.get("data_dir")
    except Exception:
        data_dir = None
    steps = int((config.get("_checkpoint") or {}).get("step", 0))
    rule = None
    if rule_path is not None:
        try:
            rule = rule_section(json.loads(Path(rule_path).read_text()), rule_model or name, notes)
        except (OSError, json.JSONDecodeError) as e:
            raise ExportError(f"{rule_path}: {e}") from e
    metrics = load_metrics(metrics_path)
    ablation = load_metrics(ablation_path)
    run_dir = checkpoint.parent
    log = training_log_summary(run_dir, steps or None)
    prepared = Path(data_dir) if data_dir and Path(data_dir, "index.json").is_file() else Path(prepared)
    data = training_data(config, prepared, Path(sources), Path(sources).parent if sources else None)
    with tempfile.TemporaryDirectory(prefix="tdcn-export-") as tmp:
        onnx_tmp = Path(tmp) / "model.onnx"
        check = export_onnx(gen, onnx_tmp)
        if not quiet:
            print(f"export: onnxruntime vs torch max abs diff {check['maxAbsDiff']:.2e} on lengths {check['lengths']} "
                  f"(ops: {', '.join(check['ops'])})", flush=True)
        meta = build_model_json(name, gen, config, norm, check, data, steps, metrics, log)
        # loadBundle checks the ONNX file against this: a damaged or swapped model.onnx fails naming the file.
        meta["onnx"]["sha256"] = _sha256(onnx_tmp)
        dest = Path(out) / name
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(onnx_tmp, dest / "model.onnx")
    curve = None
    # The run's own plot only when the log ends at this checkpoint; a snapshot of a run that trained on
    # gets a curve drawn from its part of the log.
    if log.get("loggedSteps", 0) >= training_log_summary(run_dir).get("loggedSteps", 0):
        for cand in (run_dir / "losses.png", run_dir / "loss_curve.png"):
            if cand.is_file():
                curve = cand
                break
    if curve is None and (run_dir / "log.jsonl").is_file():
        try:
            from .train import plot_losses

            with tempfile.TemporaryDirectory(prefix="tdcn-export-log-") as tmp:
                part = Path(tmp) / "log.jsonl"
                copy_log_until(run_dir / "log.jsonl", part, steps)
                plot_losses(part, dest / "loss_curve.png")
            curve = dest / "loss_curve.png" if (dest / "loss_curve.png").is_file() else None
        except Exception as e:  # plotting is optional
            print(f"export: no loss curve ({e})", file=sys.stderr)
    if curve is not None and curve != dest / "loss_curve.png":
        shutil.copyfile(curve, dest / "loss_curve.png")
    if (run_dir / "log.jsonl").is_file():  # every loss per step, up to this checkpoint: the curve's data
        copy_log_until(run_dir / "log.jsonl", dest / "log.jsonl", steps)
    (dest / "model.json").write_text(dumps_compact(nan_to_none(meta)) + "\n")
    write_parity(gen, dest)
    (dest / "MODEL_CARD.md").write_text(build_model_card(meta, log, metrics, curve is not None, checkpoint, ablation, rule))
    if not quiet:
        print(f"export: wrote {dest}/model.onnx, model.json, parity.json, MODEL_CARD.md" + (", loss_curve.png" if curve else ""))
    return dest


def main_export(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m training export", description="checkpoint -> ONNX bundle")
    ap.add_argument("--checkpoint", type=Path, required=True, help="training checkpoint (checkpoint.pt)")
    ap.add_argument("--name", required=True, help="bundle name: public/models/<name>/")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="models folder (default: public/models)")
    ap.add_argument("--metrics", type=Path, default=None, help="an evaluation JSON (python -m training evaluate --out)")
    ap.add_argument("--ablation-metrics", type=Path, default=None,
                    help="the evaluation JSON of an ablation trained at the same budget, compared in the card's summary")
    ap.add_argument("--sources", type=Path, default=DEFAULT_SOURCES, help="SOURCES.json with sha256 and licences")
    ap.add_argument("--prepared", type=Path, default=DEFAULT_PREPARED, help="prepared data folder (its index.json)")
    ap.add_argument("--rule", type=Path, default=None, help="scripts/shipping_rule.py --json output: the card's rule section")
    ap.add_argument("--rule-model", default=None, help="this model's name in --rule (default: --name)")
    ap.add_argument("--note", action="append", default=[], help="a paragraph under the rule section (repeatable)")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    if not args.checkpoint.is_file():
        print(f"export: no checkpoint at {args.checkpoint}", file=sys.stderr)
        return 1
    try:
        export_model(args.checkpoint, args.name, args.out, args.metrics, args.sources, args.prepared,
                     ablation_path=args.ablation_metrics, rule_path=args.rule, rule_model=args.rule_model, notes=args.note)
    except ExportError as e:
        print(f"export failed: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main_export())
