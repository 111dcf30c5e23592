"""`python -m training export`: a training checkpoint -> `public/models/<name>/` (model.onnx, model.json,
MODEL_CARD.md (training/model_card.py), loss_curve.png (training/plots.py), log.jsonl, parity.json).

The ONNX graph (docs/ARCHITECTURE.md, "Network features"): input `x` `(N, T + pad_left + pad_right, 223)`
float32 (normalised, edge-padded), output `y` `(N, T, 91)` float32, dynamic N and T, opset 17. BatchNorm is
folded into the convolutions and dropout removed (training/model.py `export_generator`); the traced module slices
its residuals with constant (negative) indices, so the graph has no Shape/Gather int64 arithmetic; every Conv has
explicit `pads` (zero: valid convolutions). Before anything is written, onnxruntime is checked against torch to
1e-5 on random inputs of two lengths and two batch sizes. A self-referenced checkpoint (``model.self_reference``)
gets the self-referenced graph of training/selfref_graph.py (second input ``s_ref``), checked against torch too.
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
from .model_card import build_model_card, rule_section

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "public" / "models"
DEFAULT_SOURCES = REPO / ".cache" / "data" / "SOURCES.json"
DEFAULT_PREPARED = REPO / "training" / "data" / "prepared"
OPSET = 17
PARITY_TOL = 1e-5


class ExportError(RuntimeError):
    """The export cannot go on (parity check failed, a bad rule file); nothing is left half written."""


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
        ref = [gen.forward_plain(x).numpy() if hasattr(gen, "forward_plain") else gen(x).numpy() for x in inputs]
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
    report = {
        "maxAbsDiff": err, "lengths": list(lengths), "batches": list(batches), "outputScale": scale,
        "ops": ops, "shapeOps": shape_ops, "foldError": fold_err, "padLeft": pl, "padRight": pr,
    }
    if getattr(gen, "self_reference", False):
        report.update(_self_reference_onnx(gen, path, inputs, g))
    return report


def _self_reference_onnx(gen, path: Path, inputs, g) -> dict:
    """Wrap the plain graph just written at ``path`` in the self-referenced graph (training/selfref_graph.py)
    and check it in onnxruntime against the torch generator ``gen(x, x_ref)``; rewrites ``path``."""
    import onnx
    import onnxruntime as ort
    import torch

    from .features import SLICES
    from .selfref_graph import SelfReferenceError, check_self_reference, normalise_s, self_reference_model

    sl = SLICES["s"]
    s_mean = gen.in_mean[sl].detach().cpu().numpy().astype(np.float32)
    s_std = gen.in_std[sl].detach().cpu().numpy().astype(np.float32)
    from .normalisation import CLIP_BLOCKS, CLIP_LIMIT

    clip = CLIP_LIMIT if "s" in CLIP_BLOCKS else None
    pl, pr = int(gen.pad_left), int(gen.pad_right)
    plain_bytes = path.read_bytes()
    try:
        model = self_reference_model(onnx.load_from_string(plain_bytes), s_mean, s_std, clip, pl, pr)
        sr_bytes = model.SerializeToString()
        check = check_self_reference(plain_bytes, sr_bytes, s_mean, s_std, clip, pl, pr)
    except SelfReferenceError as e:
        path.unlink(missing_ok=True)
        raise ExportError(f"self-referenced graph: {e}") from e
    sess = ort.InferenceSession(sr_bytes, providers=["CPUExecutionProvider"])
    errs, scale = [], 1.0
    for x in inputs:
        s_ref = (torch.randn(x.shape[0], sl.stop - sl.start, generator=g).numpy() * s_std * 2 + s_mean).astype(np.float32)
        x_ref = x.clone()
        x_ref[..., sl] = torch.from_numpy(normalise_s(s_ref, s_mean, s_std, clip))[:, None, :]
        with torch.no_grad():
            want = gen(x, x_ref).numpy()
        y = sess.run(["y"], {"x": x.numpy(), "s_ref": s_ref})[0]
        scale = max(scale, float(np.abs(want).max()))
        errs.append(float(np.abs(y - want).max()))
    err = max(errs)
    if not err <= PARITY_TOL * scale:
        path.unlink(missing_ok=True)
        raise ExportError(f"self-referenced graph: onnxruntime differs from torch by {err:.3g} (tolerance {PARITY_TOL} x {scale:.3g})")
    path.write_bytes(sr_bytes)
    return {"selfReference": True, "selfReferenceMaxAbsDiff": err, "selfReferenceIdentity": check["identityMaxAbsDiff"]}


# ------------------------------------------------------------------------------------------------ metadata


def git_version() -> str:
    """The checkout's commit (``git rev-parse HEAD``), or "unknown"."""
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
    # a clip prepared into a subfolder (asfamc/: the ASF/AMC clips) is trained on only by a config naming it
    subfolders = set((config.get("data") or {}).get("subfolders") or [])
    if idx.is_file():
        doc = json.loads(idx.read_text())
        for e in doc.get("files", {}).values():
            sub = str(e.get("file", "")).rpartition("/")[0]
            if e.get("status") == "ok" and e.get("use", "train") == "train" and (not sub or sub in subfolders):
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
        if not sha:  # model.json must name every training file by hash (the library refuses a bundle without)
            raise ExportError(f"training file {n} has no sha256 in {sources_path} and is not in the data folder: "
                              "run `python -m training fetch` (with the mirror) or pass --sources")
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
    """model.json (docs/ARCHITECTURE.md, "model.json") of generator ``gen``: ``norm`` its input mean/std
    ``(223,)``, ``check`` the parity report of ``export_onnx``, ``data`` from ``training_data``."""
    from .features import INPUT_BLOCKS, OUTPUT_BLOCKS
    from .contract import CANONICAL, JOINTS, PARENTS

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
    if check.get("selfReference"):
        from .selfref_graph import REF_META

        doc["selfReference"] = True
        doc["onnx"].update(REF_META)
        doc["onnx"]["selfReferenceParityMaxAbsDiff"] = check["selfReferenceMaxAbsDiff"]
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


# ------------------------------------------------------------------------------------------------ command


PARITY = {"N": 1, "T": 20, "A": 0.37, "B": 0.11, "C": 0.5, "D": 0.25, "E": 0.013}


def parity_input(N: int, T: int, A: float, B: float, C: float, D: float, E: float, pad_left: int,
                 pad_right: int, channels: int = 223) -> np.ndarray:
    """The deterministic parity input (the same formula as tests/fixtures/make_tiny_model.py), float32
    ``(N, T + pad_left + pad_right, channels)``; the pads are the model's (``gen.pad_left``, model.json)."""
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
    gen = gen.eval().float().cpu()
    extra, ref_comment = {}, ""
    with torch.no_grad():
        if getattr(gen, "self_reference", False):
            from .features import SLICES
            from .normalisation import CLIP_LIMIT
            from .selfref_graph import PARITY_REFERENCE_COMMENT, normalise_s, parity_reference

            sl = SLICES["s"]
            s_ref = parity_reference(x.shape[0])
            x_ref = x.copy()
            x_ref[..., sl] = normalise_s(s_ref, gen.in_mean[sl].numpy(), gen.in_std[sl].numpy(), CLIP_LIMIT)[:, None, :]
            y = gen(torch.from_numpy(x), torch.from_numpy(x_ref)).numpy()
            extra, ref_comment = {"referenceShape": list(s_ref.shape)}, f" {PARITY_REFERENCE_COMMENT};"
        else:
            y = gen(torch.from_numpy(x)).numpy()
    doc = {
        "comment": "x[n,t,c] = sin(A*t + B*c + C*n) + D*cos(E*t*((c mod 7) + 1)) in float64, cast to float32; "
                   f"shape [N, T + padLeft + padRight, 223];{ref_comment} y = torch (eval mode, BatchNorm not folded) [N, T, 91].",
        "torch": torch.__version__, "padLeft": pl, "padRight": pr, "input": PARITY,
        "inputShape": list(x.shape), **extra, "outputShape": list(y.shape),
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
                 notes: list[str] | None = None, stream: bool = False) -> Path:
    """Write ``out/name/`` (module doc) from a training checkpoint; returns the folder. ExportError on failure.
    ``stream``: also write the streaming step graph ``model-stream.onnx`` (training/stream.py), built from the
    model.onnx just written and checked against it, and list it in model.json's ``stream``."""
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
        except (OSError, ValueError) as e:  # json.JSONDecodeError is a ValueError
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
            from .plots import plot_losses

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
    if stream:
        from .stream import StreamExportError, export_stream

        try:
            export_stream(dest, quiet=quiet)
        except StreamExportError as e:
            raise ExportError(f"stream graph: {e}") from e
    return dest


def main_export(argv: list[str] | None = None) -> int:
    """``python -m training export``; returns the exit status."""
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
    ap.add_argument("--stream", action="store_true",
                    help="also write model-stream.onnx, the streaming step graph (training/stream.py), listed in model.json")
    args = ap.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    if not args.checkpoint.is_file():
        print(f"export: no checkpoint at {args.checkpoint}", file=sys.stderr)
        return 1
    try:
        export_model(args.checkpoint, args.name, args.out, args.metrics, args.sources, args.prepared,
                     ablation_path=args.ablation_metrics, rule_path=args.rule, rule_model=args.rule_model, notes=args.note,
                     stream=args.stream)
    except ExportError as e:
        print(f"export failed: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main_export())
