"""The native side of `npm run bench` (tools/bench/bench.ts runs this with .venv/bin/python).

    .venv/bin/python tools/bench/bench_native.py --model DIR --inputs DIR --sizes 1000,10000 --threads 1,2 \
        --runs 3 --window 512 [--json OUT]

- native onnxruntime (CPUExecutionProvider) on the same model.onnx and the same input the WASM path got:
  ``<inputs>/x_<T>.f32`` holds the normalised features ``[T, C]`` float32 that bench.ts fed to onnxruntime-web
  (and ``s_ref_<T>.f32``, ``[66]`` cm, the second input of a self-referenced graph);
  they are edge-padded and cut into the same windows of ``--window`` output frames with ``padLeft`` frames of
  context before and ``padRight`` after (model.json; ``pad`` each when absent, as the library's runWindowed), and the output is compared with the WASM output ``y_<T>.f32`` when there;
- the model's FLOPs per output frame from the ONNX graph (2 x MACs of Conv, MatMul and Gemm; element-wise ops
  are not counted), both asymptotic (a very long window) and at ``--window`` (valid convolutions compute the
  context frames of every window too);
- this CPU's measured peak: a float32 matrix multiply (torch, oneDNN/MKL) of n x n matrices, 1 and 2 threads,
  the best of several repetitions, in GFLOP/s.

Prints one JSON object (also to --json). Medians of --runs timed runs after one warm-up run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np  # noqa: E402


def model_flops(onnx_path: Path, window: int, pad: int, channels: int) -> dict:
    """``pad`` is the context of both sides together (padLeft + padRight)."""
    """FLOPs per output frame: asymptotic and for windows of ``window`` output frames."""
    import onnx
    from onnx import shape_inference

    def per_window(L: int) -> tuple[float, int]:
        m = onnx.load(str(onnx_path))
        inp = m.graph.input[0]
        dims = inp.type.tensor_type.shape.dim
        for d, v in zip(dims, [1, L, channels]):
            d.ClearField("dim_param")
            d.dim_value = v
        m = shape_inference.infer_shapes(m)
        shapes = {}
        for vi in list(m.graph.value_info) + list(m.graph.output) + list(m.graph.input):
            shapes[vi.name] = [d.dim_value for d in vi.type.tensor_type.shape.dim]
        inits = {i.name: list(i.dims) for i in m.graph.initializer}
        consts = {}
        for n in m.graph.node:
            if n.op_type == "Constant":
                for a in n.attribute:
                    if a.name == "value":
                        consts[n.output[0]] = list(a.t.dims)
        weights = {**inits, **consts}
        total = 0.0
        for n in m.graph.node:
            if n.op_type == "Conv":
                w = weights.get(n.input[1])
                out = shapes.get(n.output[0])
                if not w or not out:
                    raise ValueError(f"no shape for Conv {n.name}")
                # W [Cout, Cin/g, k...], output [N, Cout, T...]
                k = int(np.prod(w[2:])) if len(w) > 2 else 1
                t = int(np.prod(out[2:])) if len(out) > 2 else 1
                total += 2.0 * w[0] * w[1] * k * t * out[0]
            elif n.op_type in ("MatMul", "Gemm"):
                w = weights.get(n.input[1])
                out = shapes.get(n.output[0])
                if not w or not out:
                    continue
                rows = int(np.prod(out[:-1]))
                total += 2.0 * w[0] * w[1] * rows
        out_T = shapes.get(m.graph.output[0].name, [1, L - pad])[1]
        return total, out_T

    big = 16384
    f_big, t_big = per_window(big + pad)
    f_win, t_win = per_window(window + pad)
    return {"flopsPerFrame": f_big / t_big, "flopsPerFrameWindowed": f_win / t_win, "window": window,
            "outputFramesChecked": [t_big, t_win]}


def context(meta: dict) -> tuple[int, int]:
    """(padLeft, padRight) of a bundle: model.json's, or ``pad`` on each side for bundles without them."""
    pad = int(meta.get("pad", 40))
    return int(meta.get("padLeft", pad)), int(meta.get("padRight", pad))


def run_native(model: Path, meta: dict, inputs: Path, sizes: list[int], threads: list[int], runs: int, window: int) -> list[dict]:
    import onnxruntime as ort

    pad_l, pad_r = context(meta)
    name_in, name_out = meta["onnx"]["input"], meta["onnx"]["output"]
    results = []
    for th in threads:
        so = ort.SessionOptions()
        so.intra_op_num_threads = th
        so.inter_op_num_threads = 1
        so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        sess = ort.InferenceSession(str(model), so, providers=["CPUExecutionProvider"])
        C = int(sum(b["size"] for b in meta["inputBlocks"]))
        for T in sizes:
            path = inputs / f"x_{T}.f32"
            if not path.exists():
                results.append({"frames": T, "threads": th, "error": f"{path} missing"})
                continue
            x = np.fromfile(path, dtype=np.float32).reshape(T, C)
            xp = np.concatenate([np.repeat(x[:1], pad_l, 0), x, np.repeat(x[-1:], pad_r, 0)], 0)
            windows = [(a, min(a + window, T)) for a in range(0, T, window)]
            chunks = [np.ascontiguousarray(xp[a : b + pad_l + pad_r][None]) for a, b in windows]

            extra = {}
            if meta.get("selfReference"):  # the self-referenced graph's second input, as bench.ts fed it
                extra = {meta["onnx"]["referenceInput"]: np.fromfile(inputs / f"s_ref_{T}.f32", dtype=np.float32)[None]}

            def once(sess=sess, chunks=chunks, extra=extra):  # bind this iteration's session and inputs
                return np.concatenate([sess.run([name_out], {name_in: c, **extra})[0][0] for c in chunks], 0)

            y = once()  # warm-up
            times = []
            for _ in range(runs):
                t0 = time.perf_counter()
                y = once()
                times.append((time.perf_counter() - t0) * 1000.0)
            entry = {"frames": T, "threads": th, "ms": times, "msMedian": statistics.median(times)}
            ypath = inputs / f"y_{T}.f32"
            if ypath.exists():
                yw = np.fromfile(ypath, dtype=np.float32).reshape(y.shape)
                entry["maxAbsDiffVsWasm"] = float(np.max(np.abs(yw - y)))
            results.append(entry)
    return results


def matmul_peak(threads: list[int], n: int, seconds: float) -> list[dict]:
    import torch

    out = []
    a = torch.randn(n, n, dtype=torch.float32)
    b = torch.randn(n, n, dtype=torch.float32)
    for th in threads:
        torch.set_num_threads(th)
        for _ in range(3):
            torch.mm(a, b)
        best, reps = float("inf"), 0
        t_end = time.perf_counter() + seconds
        samples = []
        while time.perf_counter() < t_end or reps < 5:
            t0 = time.perf_counter()
            torch.mm(a, b)
            dt = time.perf_counter() - t0
            samples.append(dt)
            best = min(best, dt)
            reps += 1
        flop = 2.0 * n ** 3
        out.append({"threads": th, "n": n, "reps": reps, "gflopsBest": flop / best / 1e9,
                    "gflopsMedian": flop / statistics.median(samples) / 1e9})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", type=Path, required=True, help="model folder (model.json + model.onnx)")
    ap.add_argument("--inputs", type=Path, required=True, help="folder with x_<T>.f32 (and y_<T>.f32) from bench.ts")
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--window", type=int, default=512)
    ap.add_argument("--matmul-n", type=int, default=1024)
    ap.add_argument("--matmul-seconds", type=float, default=1.0)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    meta = json.loads((args.model / "model.json").read_text())
    onnx_path = args.model / meta["onnx"]["file"]
    sizes = [int(s) for s in args.sizes.split(",") if s]
    threads = [int(s) for s in args.threads.split(",") if s]
    import onnxruntime

    res: dict = {"python": platform.python_version(), "onnxruntime": onnxruntime.__version__, "numpy": np.__version__}
    C = int(sum(b["size"] for b in meta["inputBlocks"]))
    try:
        res["flops"] = model_flops(onnx_path, args.window, sum(context(meta)), C)
    except Exception as e:  # noqa: BLE001 - report, do not fail the benchmark
        res["flops"] = {"error": str(e)}
    res["native"] = run_native(onnx_path, meta, args.inputs, sizes, threads, args.runs, args.window)
    try:
        import torch

        res["torch"] = torch.__version__
        res["matmul"] = matmul_peak(threads, args.matmul_n, args.matmul_seconds)
    except Exception as e:  # noqa: BLE001
        res["matmul"] = {"error": str(e)}
    text = json.dumps(res, indent=1)
    if args.json:
        args.json.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
