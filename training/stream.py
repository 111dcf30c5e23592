"""The streaming step graph of a TDCN (docs/ARCHITECTURE.md, "Streaming"): one input frame in, one output frame
out, with each layer's past activations carried as state tensors, so the work per frame does not grow with
the window or the clip.

Built from a full graph's ONNX (``model.onnx`` as ``training/export.py`` writes it, or the tiny fixture): its nine
Conv nodes in graph order are the expand conv (k=3, d=1), three residual blocks (dilated k=3 conv, pointwise
conv), the extra conv and the head; the LeakyRelu slope is read from the graph; the input skip (``q_std``,
``q_mean``, ``r_std``, ``r_mean`` initializers) is carried over when present. The weights are the full graph's
initializers, copied bit for bit, so the step graph of a shipped bundle is that bundle's network.

Step graph ``model-stream.onnx`` (opset 17, float32, batch 1):
  inputs  ``x`` ``[1, 1, C_in]`` (one normalised frame), ``s0`` ``[1, 2, C_in]`` (the expand conv's last 2
          inputs), ``s1..s3`` ``[1, 2 d_i, W]`` (each dilated conv's last ``2 d_i`` inputs), and with the input
          skip ``s4`` ``[1, padRight, C_in]`` (the last padRight input frames; absent when padRight is 0), all
          time-major;
  outputs ``y`` ``[1, 1, C_out]`` and ``s0_next``.. (the states after this frame).
Each convolution is a Gemm on its taps (frames 0, d, 2d of its window, gathered and flattened; the weights are
the conv's, reordered tap-major): on onnxruntime-web a Conv over a window of one output frame cost several times
more. After frames ``0..n`` of the (edge-padded) input, ``y`` is the full graph's output centred on frame
``n - padRight``; it is valid once ``n >= receptiveField - 1`` (the zero initial states have left every layer).

Self-referenced bundles (model.json ``selfReference``, training/selfref_graph.py): one more input ``s_ref``
``[1, 66]`` (cm, the same every frame), and every state has batch 2 (the frame and its reference run together).

``build_stream_onnx`` checks the step graph against the full graph in onnxruntime before returning (a parity
input of 200 frames fed frame by frame).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

STREAM_FILE = "model-stream.onnx"
STREAM_PARITY_TOL = 1e-5


class StreamExportError(RuntimeError):
    """The full graph does not have the TDCN structure, or the step graph does not reproduce it."""


def _full_graph_parts(model) -> dict:
    """The conv weights, dilations, slope and input skip of a full TDCN graph."""
    from onnx import numpy_helper

    init = {i.name: numpy_helper.to_array(i) for i in model.graph.initializer}
    convs, alpha = [], None
    for n in model.graph.node:
        attrs = {a.name: a for a in n.attribute}
        if n.op_type == "Constant" and "value" in attrs:  # the exporter may hold (deduplicated) weights as Constants
            init[n.output[0]] = numpy_helper.to_array(attrs["value"].t)
        if n.op_type == "Identity" and n.input[0] in init:  # or as Identity of one initializer (equal biases)
            init[n.output[0]] = init[n.input[0]]
        if n.op_type == "Conv":
            if len(n.input) < 3 or n.input[1] not in init or n.input[2] not in init:
                raise StreamExportError(f"Conv {n.name or n.output[0]} has no weight/bias initializers")
            dil = list(attrs["dilations"].ints) if "dilations" in attrs else [1]
            convs.append({"w": init[n.input[1]].astype(np.float32), "b": init[n.input[2]].astype(np.float32),
                          "d": int(dil[0])})
        elif n.op_type == "LeakyRelu" and alpha is None:
            alpha = float(attrs["alpha"].f) if "alpha" in attrs else 0.01
    if len(convs) != 9:
        raise StreamExportError(f"expected the TDCN's 9 convolutions, found {len(convs)}")
    expand, blocks, extra, head = convs[0], [(convs[1 + 2 * i], convs[2 + 2 * i]) for i in range(3)], convs[7], convs[8]
    if expand["w"].shape[2] != 3 or expand["d"] != 1 or any(b[0]["w"].shape[2] != 3 or b[1]["w"].shape[2] != 1 for b in blocks):
        raise StreamExportError("the convolutions are not Conv(k=3, d=1) then blocks [Conv(k=3, d), Conv(k=1)]")
    skip = None
    if all(k in init for k in ("q_std", "q_mean", "r_std", "r_mean")):
        skip = {k: init[k].astype(np.float32) for k in ("q_std", "q_mean", "r_std", "r_mean")}
    return {"expand": expand, "blocks": blocks, "extra": extra, "head": head, "alpha": alpha or 0.01, "skip": skip}


def build_stream_model(full_model, pad_left: int, pad_right: int, q_slice=(66, 154), r_slice=(154, 157),
                       self_reference=None):
    """The step graph (module doc) of the full graph ``full_model`` (an ``onnx.ModelProto``); returns
    ``(model, states)`` with ``states`` the list of ``{"input", "output", "shape"}`` for model.json.

    ``self_reference`` ``(s_mean (66,), s_std (66,), clip or None)`` (training/selfref_graph.py): the step graph
    of the self-referenced model, with the second input ``s_ref`` ``[1, 66]`` cm; the frame and its reference
    run as a batch of 2 (every state ``[2, ...]``: the state of both passes) and ``y = D(x) - D(x_ref) + copy``."""
    from onnx import TensorProto, helper, numpy_helper

    p = _full_graph_parts(full_model)
    cin = int(p["expand"]["w"].shape[1])
    width = int(p["expand"]["w"].shape[0])
    cout = int(p["head"]["w"].shape[0])
    dil = [int(b[0]["d"]) for b in p["blocks"]]
    rf = 1 + 2 * (1 + sum(dil))
    if pad_left + pad_right + 1 != rf:
        raise StreamExportError(f"padLeft + padRight + 1 = {pad_left + pad_right + 1} but the graph's receptive field is {rf}")
    causal = pad_right == 0
    B = 1 if self_reference is None else 2
    nodes, inits, inputs, outputs, states = [], [], [], [], []
    counter = [0]

    def const(name, arr, dtype=None):
        arr = np.asarray(arr, dtype=dtype)
        inits.append(numpy_helper.from_array(arr, name))
        return name

    def node(op, ins, **attrs):
        counter[0] += 1
        out = f"{op.lower()}_{counter[0]}"
        nodes.append(helper.make_node(op, ins, [out], **attrs))
        return out

    def slice_t(x, start, end, axis=2):
        return node("Slice", [x, const(f"sl_{counter[0]}_s", [start], np.int64), const(f"sl_{counter[0]}_e", [end], np.int64),
                              const(f"sl_{counter[0]}_a", [axis], np.int64)])

    def state(name, shape):
        inputs.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, shape))
        outputs.append(helper.make_tensor_value_info(f"{name}_next", TensorProto.FLOAT, shape))
        states.append({"input": name, "output": f"{name}_next", "shape": list(shape)})
        return name

    def shape(name, dims):
        return const(name, np.asarray(dims, np.int64))

    def gemm(x2, c, tag):
        """[B, k C_in] x the conv's weight as a matrix [k C_in, C_out] (tap-major) + bias -> [1, C_out]."""
        w = np.asarray(c["w"], np.float32)  # [C_out, C_in, k]
        wm = np.ascontiguousarray(w.transpose(2, 1, 0).reshape(w.shape[2] * w.shape[1], w.shape[0]))
        return node("Gemm", [x2, const(f"{tag}.weight", wm), const(f"{tag}.bias", np.asarray(c["b"], np.float32))])

    def act(x):
        return node("LeakyRelu", [x], alpha=p["alpha"])

    def ring_conv(h3, c, reach, d, tag):
        """The dilated conv of (state of `reach` past frames, h3 [1, 1, C]); returns (output [1, C_out], window
        [1, reach + 1, C]) and writes the new state. The taps are the window's frames 0, d, 2d."""
        C = int(c["w"].shape[1])
        s = state(f"s{len(states)}", [B, reach, C])
        win = node("Concat", [s, h3], axis=1)  # [B, reach + 1, C], time-major
        nodes.append(helper.make_node("Slice", [win, const(f"{s}_st", [1], np.int64), const(f"{s}_en", [reach + 1], np.int64),
                                                const(f"{s}_ax", [1], np.int64)], [f"{s}_next"]))
        taps = win if d == 1 else node("Gather", [win, const(f"{s}_taps", np.asarray([0, d, 2 * d], np.int64))], axis=1)
        flat = node("Reshape", [taps, shape(f"{s}_flat", [B, 3 * C])])
        return gemm(flat, c, tag), win

    inputs.append(helper.make_tensor_value_info("x", TensorProto.FLOAT, [1, 1, cin]))
    xin = "x"
    if self_reference is not None:
        xin = _reference_pair(self_reference, cin, inputs, nodes, const, node)  # [2, 1, C_in]: x and x_ref
    h = act(ring_conv(xin, p["expand"], 2, 1, "expand.conv")[0])  # [B, W]
    w3 = shape("frame_w", [B, 1, width])
    w2 = None if causal else shape("row_w", [B, width])  # the centred blocks only (an unused initializer warns at load)
    for i, (dc, pc) in enumerate(p["blocks"]):
        d = int(dc["d"])
        h3 = node("Reshape", [h, w3])
        z, win = ring_conv(h3, dc, 2 * d, d, f"blocks.{i}.dilated.conv")
        res = h if causal else node("Reshape", [slice_t(win, d, d + 1, axis=1), w2])  # the centre of the block's window
        z = act(gemm(act(z), pc, f"blocks.{i}.pointwise.conv"))
        h = node("Add", [res, z])
    h = act(gemm(h, p["extra"], "extra.conv"))
    y = node("Reshape", [gemm(h, p["head"], "head"), shape("frame_out", [B, 1, cout])])  # [B, 1, C_out]
    if self_reference is not None:
        if p["skip"] is None:
            raise StreamExportError("a self-referenced graph needs the input skip (q_std, q_mean, r_std, r_mean)")
        y = node("Sub", [slice_t(y, 0, 1, axis=0), slice_t(y, 1, 2, axis=0)])  # D(x) - D(x_ref), [1, 1, C_out]
    if p["skip"] is not None:
        if pad_right > 0:
            sx = state(f"s{len(states)}", [B, pad_right, cin])
            xs = node("Concat", [sx, xin], axis=1)  # [B, padRight + 1, C_in]
            nodes.append(helper.make_node("Slice", [xs, const("sx_st", [1], np.int64), const("sx_en", [pad_right + 1], np.int64),
                                                    const("sx_ax", [1], np.int64)], [f"{sx}_next"]))
            xc = slice_t(xs, 0, 1, axis=1)
        else:
            xc = xin
        if self_reference is not None:
            xc = slice_t(xc, 0, 1, axis=0)  # the copy: the source's own q and r (the same in both halves)
        q = node("Add", [node("Mul", [slice_t(xc, q_slice[0], q_slice[1]), const("q_std", p["skip"]["q_std"])]),
                         const("q_mean", p["skip"]["q_mean"])])
        r = node("Add", [node("Mul", [slice_t(xc, r_slice[0], r_slice[1]), const("r_std", p["skip"]["r_std"])]),
                         const("r_mean", p["skip"]["r_mean"])])
        y = node("Add", [y, node("Concat", [q, r], axis=2)])
    nodes.append(helper.make_node("Identity", [y], ["y"]))
    outs = [helper.make_tensor_value_info("y", TensorProto.FLOAT, [1, 1, cout])] + outputs
    graph = helper.make_graph(nodes, "tdcn_stream_step", inputs, outs, inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], producer_name="tdcn-retarget")
    model.ir_version = min(model.ir_version, 8)
    import onnx

    onnx.checker.check_model(model)
    return model, states


def _reference_pair(self_reference, cin: int, inputs: list, nodes: list, const, node) -> str:
    """Nodes turning the inputs ``x`` ``[1, 1, C_in]`` and ``s_ref`` ``[1, 66]`` cm into ``[x; x_ref]``
    ``[2, 1, C_in]`` (x_ref: x with the s block replaced by s_ref normalised and clamped as in
    training/selfref_graph.py). Appends ``s_ref`` to ``inputs``; returns the pair's name."""
    from onnx import TensorProto, helper

    from .selfref_graph import REF_INPUT

    s_mean, s_std, clip = self_reference
    ns = int(np.asarray(s_mean).shape[0])
    inputs.append(helper.make_tensor_value_info(REF_INPUT, TensorProto.FLOAT, [1, ns]))
    z = node("Div", [node("Sub", [REF_INPUT, const("sr_s_mean", np.asarray(s_mean, np.float32))]),
                     const("sr_s_std", np.asarray(s_std, np.float32))])
    if clip is not None:
        z = node("Clip", [z, const("sr_lo", np.asarray(-clip, np.float32)), const("sr_hi", np.asarray(clip, np.float32))])
    s3 = node("Reshape", [z, const("sr_s_shape", np.asarray([1, 1, ns], np.int64))])
    pqr = node("Slice", ["x", const("sr_pqr_s", [0], np.int64), const("sr_pqr_e", [cin - ns], np.int64),
                         const("sr_pqr_a", [2], np.int64)])
    x_ref = node("Concat", [pqr, s3], axis=2)
    return node("Concat", ["x", x_ref], axis=0)


def run_stream(sess, states: list[dict], frames: np.ndarray, s_ref: np.ndarray | None = None) -> np.ndarray:
    """Feed ``frames`` ``[L, C_in]`` through a step session from zero states (with ``s_ref`` ``[1, 66]`` cm on
    every frame for a self-referenced graph); returns every ``y`` ``[L, C_out]``."""
    st = {s["input"]: np.zeros(s["shape"], np.float32) for s in states}
    names = ["y"] + [s["output"] for s in states]
    extra = {} if s_ref is None else {"s_ref": np.asarray(s_ref, np.float32)}
    ys = []
    for t in range(frames.shape[0]):
        outs = sess.run(names, {"x": frames[t : t + 1][None].astype(np.float32), **st, **extra})
        ys.append(outs[0][0, 0])
        st = {s["input"]: o for s, o in zip(states, outs[1:])}
    return np.stack(ys)


def check_stream(full_bytes: bytes, stream_bytes: bytes, states: list[dict], pad_left: int, pad_right: int,
                 T: int = 120, seed: int = 0) -> tuple[float, float]:
    """``(max abs difference, max(1, max |y|))`` between the step graph fed frame by frame and the full graph on
    a random input of ``T + pad_left + pad_right`` frames (onnxruntime, CPU, one thread); a self-referenced
    full graph (a second input ``s_ref``) gets a random reference target too."""
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = 1
    so.inter_op_num_threads = 1
    full = ort.InferenceSession(full_bytes, so, providers=["CPUExecutionProvider"])
    step = ort.InferenceSession(stream_bytes, so, providers=["CPUExecutionProvider"])
    cin = full.get_inputs()[0].shape[2]
    x = np.random.default_rng(seed).standard_normal((T + pad_left + pad_right, int(cin))).astype(np.float32)
    s_ref = None
    feed = {full.get_inputs()[0].name: x[None]}
    if len(full.get_inputs()) > 1:
        s_ref = (np.random.default_rng(seed + 1).standard_normal((1, int(full.get_inputs()[1].shape[1]))) * 20).astype(np.float32)
        feed[full.get_inputs()[1].name] = s_ref
    ref = full.run(None, feed)[0][0]  # [T, C_out]
    ys = run_stream(step, states, x, s_ref)[pad_left + pad_right :]
    if ys.shape != ref.shape:
        raise StreamExportError(f"step graph gave {ys.shape} frames, the full graph {ref.shape}")
    return float(np.abs(ys - ref).max()), max(1.0, float(np.abs(ref).max()))


def export_stream(bundle_dir: Path, quiet: bool = False) -> dict:
    """Write ``model-stream.onnx`` beside ``bundle_dir``'s model.onnx, built from its initializers, after the
    parity check; add ``stream`` to its model.json. Returns the ``stream`` entry."""
    import hashlib

    import onnx

    bundle_dir = Path(bundle_dir)
    meta_path = bundle_dir / "model.json"
    meta = json.loads(meta_path.read_text())
    pl = int(meta.get("padLeft", meta["pad"]))
    pr = int(meta.get("padRight", meta["pad"]))
    full_path = bundle_dir / meta["onnx"]["file"]
    full_bytes = full_path.read_bytes()
    sr = None
    if meta.get("selfReference"):
        from .selfref_graph import s_normalisation

        sr = s_normalisation(meta)
    model, states = build_stream_model(onnx.load_from_string(full_bytes), pl, pr, self_reference=sr)
    stream_bytes = model.SerializeToString()
    err, scale = check_stream(full_bytes, stream_bytes, states, pl, pr)
    if not err <= STREAM_PARITY_TOL * scale:
        raise StreamExportError(f"the step graph differs from {full_path} by {err:.3g} "
                                f"(tolerance {STREAM_PARITY_TOL} x {scale:.3g}); nothing written")
    (bundle_dir / STREAM_FILE).write_bytes(stream_bytes)
    entry = {
        "file": STREAM_FILE, "input": "x", "output": "y", "states": states, "delay": pr, "opset": 17,
        "builtFrom": {"file": meta["onnx"]["file"], "sha256": hashlib.sha256(full_bytes).hexdigest()},
        "parityMaxAbsDiff": err, "sha256": hashlib.sha256(stream_bytes).hexdigest(),
    }
    if sr is not None:
        entry["referenceInput"] = "s_ref"
    meta["stream"] = entry
    from .export import dumps_compact

    meta_path.write_text(dumps_compact(meta) + "\n")
    if not quiet:
        print(f"export: wrote {bundle_dir / STREAM_FILE} (step graph; max abs diff to the full graph {err:.2e})")
    return entry


def main_export_stream(argv: list[str] | None = None) -> int:
    """``python -m training export-stream --bundle DIR``; returns the exit status."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m training export-stream",
                                 description="a bundle's model.onnx -> model-stream.onnx (the streaming step graph)")
    ap.add_argument("--bundle", type=Path, required=True, help="bundle folder (model.json, model.onnx)")
    args = ap.parse_args(argv)
    try:
        export_stream(args.bundle)
    except (StreamExportError, OSError, KeyError, ValueError) as e:
        print(f"export-stream failed: {e}", file=sys.stderr)
        return 1
    return 0
