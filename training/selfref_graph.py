"""The self-referenced ONNX graph (docs/ARCHITECTURE.md, "Self reference"), built from a plain one by graph surgery.

A plain graph (training/export.py, with the input skip): ``y = G(x) = copy(x) + D(x)``, input ``x``
``[N, T + pad, 223]`` normalised. The self-referenced graph adds a second input ``s_ref`` ``[N, 66]``, the
reference target's canonical offsets in raw cm (root row zero: the source's offsets times L(target) / L(source),
src/model/features.ts ``referenceOffsets``), and computes

    x_ref = x with its s block replaced by clamp((s_ref - mean_s) / std_s)      (every frame)
    [y_a; y_b] = G([x; x_ref])                                                 (one pass of batch 2N)
    y = (y_a - y_b) + copy(x)  =  copy + D(x) - D(x_ref)

with the graph's own copy of the s normalisation (model.json's mean and std, float32) and clamp. The plain
graph's nodes and initializers are kept bit for bit (its input renamed ``xx``, output ``yy``); the new nodes
use no Shape/Expand arithmetic (the time broadcast is ``0 * x_s + s``).

``python -m training self-reference --bundle DIR [--out DIR2]`` rewrites an exported bundle this way (no
retraining): model.onnx, model.json ``selfReference`` and ``onnx.referenceInput``, parity.json (onnxruntime on
the new graph), the stream graph when the bundle has one, and a card section. Before anything is written the
new graph is checked in onnxruntime against the plain graph run twice (``PARITY_TOL``), and the known answer
(s_ref = the target's own s: the copy) is checked too.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import shutil
import sys
from pathlib import Path

import numpy as np

from .normalisation import INPUT_BLOCKS

REF_INPUT = "s_ref"
PARITY_TOL = 1e-5
CARD_HEADING = "## Self reference"
#: model.json ``onnx`` entries of a self-referenced graph.
REF_META = {"referenceInput": REF_INPUT, "referenceShape": ["N", 66],
            "referenceUnits": "cm: the reference target's canonical offsets (root row zero), raw; the graph "
                              "normalises them with model.json's s mean and std and clamp"}


class SelfReferenceError(RuntimeError):
    """The graph or bundle cannot be made self-referenced (no input skip, already done, parity failed)."""


def _slices() -> dict[str, tuple[int, int]]:
    out, o = {}, 0
    for name, n in INPUT_BLOCKS:
        out[name] = (o, o + n)
        o += n
    return out


def s_normalisation(meta: dict) -> tuple[np.ndarray, np.ndarray, float | None]:
    """``(mean_s (66,), std_s (66,), clip limit or None)`` float32 from model.json's ``normalisation``."""
    a, b = _slices()["s"]
    norm = meta["normalisation"]
    clip = norm.get("clip")
    limit = float(clip["limit"]) if clip and "s" in clip.get("blocks", []) else None
    mean = np.asarray(norm["mean"], np.float32)[a:b]
    std = np.asarray(norm["std"], np.float32)[a:b]
    if mean.shape != (b - a,) or std.shape != (b - a,):
        raise SelfReferenceError(f"model.json normalisation: expected {INPUT_BLOCKS} channels, got {len(norm['mean'])}")
    return mean, std, limit


def self_reference_model(plain, s_mean: np.ndarray, s_std: np.ndarray, clip: float | None, pad_left: int,
                         pad_right: int):
    """The self-referenced graph (module doc) of the plain graph ``plain`` (``onnx.ModelProto`` with inputs
    ``x``, output ``y`` and the input skip's ``q_std``/``q_mean``/``r_std``/``r_mean`` initializers)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    g = plain.graph
    if [i.name for i in g.input] != ["x"] or [o.name for o in g.output] != ["y"]:
        raise SelfReferenceError(f"expected a plain graph with input x and output y, got inputs "
                                 f"{[i.name for i in g.input]} outputs {[o.name for o in g.output]}")
    inits = {i.name for i in g.initializer}
    skip = ("q_std", "q_mean", "r_std", "r_mean")
    if not all(k in inits for k in skip):
        raise SelfReferenceError("the graph has no input skip (q_std, q_mean, r_std, r_mean): self reference needs "
                                 "the copy it corrects")
    sl = _slices()
    C = sl["s"][1]
    new_inits = [numpy_helper.from_array(np.asarray(v), n) for n, v in (
        ("sr_s_mean", s_mean.astype(np.float32)), ("sr_s_std", s_std.astype(np.float32)),
        ("sr_zero", np.zeros((), np.float32)), ("sr_axis1", np.asarray([1], np.int64)),
        ("sr_ps_s", np.asarray([0], np.int64)), ("sr_ps_e", np.asarray([sl["s"][0]], np.int64)),
        ("sr_s_s", np.asarray([sl["s"][0]], np.int64)), ("sr_s_e", np.asarray([C], np.int64)),
        ("sr_ax2", np.asarray([2], np.int64)), ("sr_ax1", np.asarray([1], np.int64)),
        ("sr_c_s", np.asarray([pad_left], np.int64)),
        ("sr_c_e", np.asarray([-pad_right if pad_right > 0 else np.iinfo(np.int64).max], np.int64)),
        ("sr_q_s", np.asarray([sl["q"][0]], np.int64)), ("sr_q_e", np.asarray([sl["q"][1]], np.int64)),
        ("sr_r_s", np.asarray([sl["r"][0]], np.int64)), ("sr_r_e", np.asarray([sl["r"][1]], np.int64)),
    )]
    if clip is not None:
        new_inits += [numpy_helper.from_array(np.asarray(-clip, np.float32), "sr_lo"),
                      numpy_helper.from_array(np.asarray(clip, np.float32), "sr_hi")]
    mk = helper.make_node
    pre = [
        mk("Sub", [REF_INPUT, "sr_s_mean"], ["sr_s_c"]),
        mk("Div", ["sr_s_c", "sr_s_std"], ["sr_s_z" if clip is not None else "sr_s_n"]),
    ]
    if clip is not None:
        pre.append(mk("Clip", ["sr_s_z", "sr_lo", "sr_hi"], ["sr_s_n"]))
    pre += [
        mk("Unsqueeze", ["sr_s_n", "sr_axis1"], ["sr_s_u"]),                      # [N, 1, 66]
        mk("Slice", ["x", "sr_ps_s", "sr_ps_e", "sr_ax2"], ["sr_x_pqr"]),           # [N, T', 157]
        mk("Slice", ["x", "sr_s_s", "sr_s_e", "sr_ax2"], ["sr_x_s"]),               # [N, T', 66]
        mk("Mul", ["sr_x_s", "sr_zero"], ["sr_x_0"]),
        mk("Add", ["sr_x_0", "sr_s_u"], ["sr_s_t"]),                                # s_ref on every frame
        mk("Concat", ["sr_x_pqr", "sr_s_t"], ["sr_x_ref"], axis=2),
        mk("Concat", ["x", "sr_x_ref"], ["xx"], axis=0),                            # [2N, T', 223]
    ]
    body = []
    for n in g.node:
        m = onnx.NodeProto()
        m.CopyFrom(n)
        for k, v in enumerate(m.input):
            if v == "x":
                m.input[k] = "xx"
        for k, v in enumerate(m.output):
            if v == "y":
                m.output[k] = "yy"
        body.append(m)
    post = [
        mk("Split", ["yy"], ["sr_y_a", "sr_y_b"], axis=0),
        mk("Slice", ["x", "sr_c_s", "sr_c_e", "sr_ax1"], ["sr_xc"]),                # the output frames' inputs
        mk("Slice", ["sr_xc", "sr_q_s", "sr_q_e", "sr_ax2"], ["sr_xq"]),
        mk("Slice", ["sr_xc", "sr_r_s", "sr_r_e", "sr_ax2"], ["sr_xr"]),
        mk("Mul", ["sr_xq", "q_std"], ["sr_q1"]), mk("Add", ["sr_q1", "q_mean"], ["sr_q"]),
        mk("Mul", ["sr_xr", "r_std"], ["sr_r1"]), mk("Add", ["sr_r1", "r_mean"], ["sr_r"]),
        mk("Concat", ["sr_q", "sr_r"], ["sr_copy"], axis=2),
        mk("Sub", ["sr_y_a", "sr_y_b"], ["sr_d"]),
        mk("Add", ["sr_d", "sr_copy"], ["y"]),
    ]
    x_info = onnx.ValueInfoProto()
    x_info.CopyFrom(g.input[0])
    y_info = onnx.ValueInfoProto()
    y_info.CopyFrom(g.output[0])
    ref_info = helper.make_tensor_value_info(REF_INPUT, TensorProto.FLOAT, [x_info.type.tensor_type.shape.dim[0].dim_param or "N", C - sl["s"][0]])
    graph = helper.make_graph(pre + body + post, "tdcn_self_reference", [x_info, ref_info], [y_info],
                              list(g.initializer) + new_inits)
    model = helper.make_model(graph, opset_imports=list(plain.opset_import), producer_name="tdcn-retarget")
    model.ir_version = plain.ir_version
    onnx.checker.check_model(model)
    return model


def _session(data: bytes):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = 1
    so.inter_op_num_threads = 1
    return ort.InferenceSession(data, so, providers=["CPUExecutionProvider"])


def normalise_s(s_ref: np.ndarray, s_mean, s_std, clip) -> np.ndarray:
    """The graph's s normalisation in numpy float32: ``(N, 66)`` cm -> ``(N, 66)``."""
    z = (s_ref.astype(np.float32) - s_mean) / s_std
    return np.clip(z, -clip, clip) if clip is not None else z


def check_self_reference(plain_bytes: bytes, sr_bytes: bytes, s_mean, s_std, clip, pad_left: int, pad_right: int,
                         seed: int = 0) -> dict:
    """onnxruntime checks of the self-referenced graph: against ``plain(x) - plain(x_ref) + copy(x)`` on random
    inputs (two batch sizes and lengths), and the known answer: with s_ref = the target's own s (x's s block
    de-normalised) the output is the copy. Returns ``{"maxAbsDiff", "identityMaxAbsDiff", "scale"}``; raises
    SelfReferenceError past ``PARITY_TOL`` times the output scale."""
    plain, sr = _session(plain_bytes), _session(sr_bytes)
    skip = _skip_constants(plain_bytes)
    sl = _slices()
    a, b = sl["s"]
    rng = np.random.default_rng(seed)
    errs, ident, scale = [], [], 1.0
    for n, t in ((1, 9), (3, 30)):
        x = rng.standard_normal((n, t + pad_left + pad_right, b)).astype(np.float32)
        x[..., a:b] = x[:, :1, a:b]  # s is the same on every frame
        xc = x[:, pad_left : x.shape[1] - pad_right]
        copy = np.concatenate((xc[..., sl["q"][0] : sl["q"][1]] * skip["q_std"] + skip["q_mean"],
                               xc[..., sl["r"][0] : sl["r"][1]] * skip["r_std"] + skip["r_mean"]), -1)
        s_ref = (rng.standard_normal((n, b - a)) * s_std * 2 + s_mean).astype(np.float32)
        x_ref = x.copy()
        x_ref[..., a:b] = normalise_s(s_ref, s_mean, s_std, clip)[:, None, :]
        want = plain.run(["y"], {"x": x})[0] - plain.run(["y"], {"x": x_ref})[0] + copy
        y = sr.run(["y"], {"x": x, REF_INPUT: s_ref})[0]
        scale = max(scale, float(np.abs(want).max()))
        errs.append(float(np.abs(y - want).max()))
        s_own = (x[:, 0, a:b] * s_std + s_mean).astype(np.float32)  # |x| < clip: no clamped channel
        x_own = x.copy()
        x_own[..., a:b] = normalise_s(s_own, s_mean, s_std, clip)[:, None, :]
        ident.append(float(np.abs(sr.run(["y"], {"x": x_own, REF_INPUT: s_own})[0] - copy).max()))
    err, ierr = max(errs), max(ident)
    if not err <= PARITY_TOL * scale:
        raise SelfReferenceError(f"the self-referenced graph differs from plain(x) - plain(x_ref) + copy by {err:.3g} "
                                 f"(tolerance {PARITY_TOL} x {scale:.3g})")
    if not ierr <= PARITY_TOL * scale:
        raise SelfReferenceError(f"onto the target's own proportions the self-referenced graph is {ierr:.3g} from the copy")
    return {"maxAbsDiff": err, "identityMaxAbsDiff": ierr, "scale": scale}


def _skip_constants(model_bytes: bytes) -> dict[str, np.ndarray]:
    import onnx
    from onnx import numpy_helper

    m = onnx.load_from_string(model_bytes)
    return {i.name: numpy_helper.to_array(i) for i in m.graph.initializer if i.name in ("q_std", "q_mean", "r_std", "r_mean")}


# ------------------------------------------------------------------------------------------------ parity input


def parity_reference(N: int, n_channels: int = 66) -> np.ndarray:
    """The deterministic parity s_ref ``(N, 66)`` cm (also built by tests/model-default.test.ts):
    ``s_ref[n, c] = 12 sin(0.7 c + 0.3 n + 0.1)``, cast to float32."""
    n = np.arange(N, dtype=np.float64)[:, None]
    c = np.arange(n_channels, dtype=np.float64)[None, :]
    return (12.0 * np.sin(0.7 * c + 0.3 * n + 0.1)).astype(np.float32)


PARITY_REFERENCE_COMMENT = "s_ref[n,c] = 12*sin(0.7*c + 0.3*n + 0.1) in float64, cast to float32; shape [N, 66] (cm)"


# ------------------------------------------------------------------------------------------------ the bundle


def self_reference_bundle(bundle: Path, out: Path | None = None, quiet: bool = False) -> dict:
    """Rewrite ``bundle`` (or a copy of it at ``out``) with the self-referenced graph (module doc). Returns the
    check report. Nothing is written when a check fails."""
    import onnx

    from .export import PARITY, dumps_compact, parity_input

    bundle = Path(bundle)
    meta_path = bundle / "model.json"
    if not meta_path.is_file():
        raise SelfReferenceError(f"{meta_path}: no model.json")
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    if meta.get("selfReference"):
        raise SelfReferenceError(f"{meta_path}: selfReference is already true")
    onnx_path = bundle / meta["onnx"]["file"]
    if not onnx_path.is_file():
        raise SelfReferenceError(f"{onnx_path}: the ONNX file model.json names is missing")
    plain_bytes = onnx_path.read_bytes()
    pl, pr = int(meta.get("padLeft", meta["pad"])), int(meta.get("padRight", meta["pad"]))
    s_mean, s_std, clip = s_normalisation(meta)
    sr_model = self_reference_model(onnx.load_from_string(plain_bytes), s_mean, s_std, clip, pl, pr)
    sr_bytes = sr_model.SerializeToString()
    report = check_self_reference(plain_bytes, sr_bytes, s_mean, s_std, clip, pl, pr)
    if out is not None and Path(out).resolve() != bundle.resolve():
        out = Path(out)
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(bundle, out)
        bundle, meta_path, onnx_path = out, out / "model.json", out / meta["onnx"]["file"]
    onnx_path.write_bytes(sr_bytes)
    meta["selfReference"] = True
    meta["onnx"].update(REF_META)
    meta["onnx"]["selfReferenceParityMaxAbsDiff"] = report["maxAbsDiff"]
    meta["onnx"]["builtFrom"] = {"sha256": hashlib.sha256(plain_bytes).hexdigest(),
                                 "by": "python -m training self-reference"}
    meta["onnx"]["sha256"] = hashlib.sha256(sr_bytes).hexdigest()
    x = parity_input(**PARITY, pad_left=pl, pad_right=pr)
    s_ref = parity_reference(x.shape[0])
    y = _session(sr_bytes).run(["y"], {"x": x, REF_INPUT: s_ref})[0]
    (bundle / "parity.json").write_text(json.dumps({
        "comment": "x[n,t,c] = sin(A*t + B*c + C*n) + D*cos(E*t*((c mod 7) + 1)) in float64, cast to float32; "
                   f"shape [N, T + padLeft + padRight, 223]; {PARITY_REFERENCE_COMMENT}; y = onnxruntime (CPU) on "
                   "the self-referenced graph built by python -m training self-reference from the plain graph "
                   "(the torch reference needs the checkpoint) [N, T, 91].",
        "reference": "onnxruntime", "padLeft": pl, "padRight": pr, "input": PARITY,
        "inputShape": list(x.shape), "referenceShape": list(s_ref.shape), "outputShape": list(y.shape),
        "output": [float(v) for v in y.reshape(-1)],
    }, separators=(",", ":")) + "\n")
    had_stream = "stream" in meta
    meta.pop("stream", None)
    meta_path.write_text(dumps_compact(meta) + "\n")
    if had_stream:
        from .stream import export_stream

        export_stream(bundle, quiet=quiet)
    card = bundle / "MODEL_CARD.md"
    if card.is_file():
        card.write_text(card_with_section(card.read_text(encoding="utf-8"), report))
    if not quiet:
        print(f"self-reference: wrote {onnx_path} (max abs diff to plain(x) - plain(x_ref) + copy "
              f"{report['maxAbsDiff']:.2e}; onto its own proportions {report['identityMaxAbsDiff']:.2e} from the copy)")
    return report


def card_with_section(text: str, report: dict, figures: str | None = None) -> str:
    """MODEL_CARD.md with its "Self reference" section written (replaced when present)."""
    lines = [
        CARD_HEADING,
        "",
        "The graph is self-referenced (model.json `selfReference`; docs/ARCHITECTURE.md, \"Self reference\"): "
        "it runs the network twice in one batch, on the input and on the input for a reference target with the "
        "source's own proportions at the target's size (second input `s_ref`), and outputs the copy plus the "
        "difference of the two corrections. Onto the source's own skeleton or one scaled uniformly the output is "
        "the copy, exactly, whatever the weights; elsewhere it moves only by what the change of proportions asks.",
        "It was built from the plain graph by `python -m training self-reference` **without retraining** (the "
        f"weights are unchanged); onnxruntime parity to plain(x) - plain(x_ref) + copy: {report['maxAbsDiff']:.2g} "
        f"(onto its own proportions, to the copy: {report['identityMaxAbsDiff']:.2g}).",
        "",
    ]
    if figures:
        lines += [figures.rstrip("\n"), ""]
    section = "\n".join(lines)
    pattern = re.compile(rf"^{re.escape(CARD_HEADING)}\n.*?(?=^## |\Z)", re.S | re.M)
    if pattern.search(text):
        return pattern.sub(section + "\n", text, count=1).rstrip("\n") + "\n"
    m = re.search(r"^## Training$", text, re.M)
    if m:
        return text[: m.start()] + section + "\n" + text[m.start():]
    return text.rstrip("\n") + "\n\n" + section


def main_self_reference(argv: list[str] | None = None) -> int:
    """``python -m training self-reference``; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m training self-reference",
                                 description="an exported bundle -> the same weights in a self-referenced graph")
    ap.add_argument("--bundle", type=Path, required=True, help="bundle folder (model.json, model.onnx)")
    ap.add_argument("--out", type=Path, default=None, help="write a copy here instead of rewriting --bundle")
    args = ap.parse_args(argv)
    try:
        self_reference_bundle(args.bundle, args.out)
    except (SelfReferenceError, OSError, KeyError, ValueError) as e:
        print(f"self-reference failed: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main_self_reference())
