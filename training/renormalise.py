"""`python -m training renormalise [DIR ...]`: apply the input-normalisation rule to an exported bundle.

Bundles exported before the rule (training/normalisation.py) stored constant channels' std as 1 and kept
noise-level stds (down to 2e-6 cm), which turn a rig unlike the training rigs into tens of thousands of stds.
This rewrites a bundle without retraining:

- model.json: ``normalisation.std`` floored per block (``floor_std`` of the stds, constant channels, stored as
  exactly 1, counted as 0), ``normalisation.stdFloor`` and ``normalisation.clip`` recorded;
- model.onnx: the graph's own copies of the q and r normalisation (the input skip's ``q_std``/``r_std``
  initializers) set to the same floored values. When they change, parity.json is recomputed with onnxruntime
  on the rewritten graph (its torch reference cannot be recomputed without the checkpoint) and says so; when
  they do not (the floor only moved p and s channels, which only model.json holds), the graph, its bytes and
  parity.json stay as they are;
- MODEL_CARD.md: an "Input normalisation" section saying what changed and that the weights did not.

Running it twice changes nothing the second time.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
from pathlib import Path

import numpy as np

from .normalisation import CLIP_BLOCKS, CLIP_LIMIT, INPUT_BLOCKS, STD_FLOOR_FRACTION, STD_TYPICAL_MIN, floor_std, raw_std

REPO = Path(__file__).resolve().parent.parent
DEFAULT_BUNDLE = REPO / "public" / "models" / "default"
#: The graph initializers that hold a copy of the input normalisation (training/export.py ``_graph_module``).
GRAPH_COPIES = {"q_std": "q", "r_std": "r"}
CARD_HEADING = "## Input normalisation"


class RenormaliseError(Exception):
    """A bundle that cannot be rewritten (missing file, unexpected graph); the message names the file."""


def _block_slices() -> dict[str, slice]:
    out, o = {}, 0
    for name, n in INPUT_BLOCKS:
        out[name] = slice(o, o + n)
        o += n
    return out


def renormalise_bundle(bundle: Path) -> dict:
    """Rewrite ``bundle`` (a folder with model.json and its ONNX file). Returns a report:
    ``{"changed": [channel indices], "graphChanged": bool, "before": {...}, "after": {...}}``."""
    from .export import dumps_compact, normalisation_rule, parity_input, PARITY

    meta_path = bundle / "model.json"
    if not meta_path.is_file():
        raise RenormaliseError(f"{meta_path}: no model.json")
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    norm = meta["normalisation"]
    old = np.asarray(norm["std"], np.float64)
    # A bundle that already has the rule holds floored stds (1.0 is then a real value, and flooring is idempotent).
    new = floor_std(old if "stdFloor" in norm else raw_std(old))
    changed = [int(i) for i in np.nonzero(new != old)[0]]

    onnx_path = bundle / meta["onnx"]["file"]
    if not onnx_path.is_file():
        raise RenormaliseError(f"{onnx_path}: the ONNX file model.json names is missing")
    import onnx
    from onnx import numpy_helper

    model = onnx.load(str(onnx_path))
    slices = _block_slices()
    graph_changed = False
    for init in model.graph.initializer:
        block = GRAPH_COPIES.get(init.name)
        if block is None:
            continue
        have = numpy_helper.to_array(init).astype(np.float64)
        want = new[slices[block]].astype(np.float32)
        if have.shape != want.shape:
            raise RenormaliseError(f"{onnx_path}: initializer {init.name} has shape {have.shape}, the {block} block {want.shape}")
        if np.any(have.astype(np.float32) != want):
            init.CopyFrom(numpy_helper.from_array(want, init.name))
            graph_changed = True

    norm["std"] = [float(v) for v in new]
    norm.update(normalisation_rule(STD_FLOOR_FRACTION, STD_TYPICAL_MIN, CLIP_LIMIT, CLIP_BLOCKS))
    if graph_changed:
        onnx.save(model, str(onnx_path))
        if "sha256" in meta["onnx"]:
            meta["onnx"]["sha256"] = hashlib.sha256(onnx_path.read_bytes()).hexdigest()
        _write_onnxruntime_parity(onnx_path, bundle / "parity.json", meta, parity_input, PARITY)
    meta_path.write_text(dumps_compact(meta) + "\n")
    card = bundle / "MODEL_CARD.md"
    if card.is_file() and (changed or graph_changed or CARD_HEADING not in card.read_text(encoding="utf-8")):
        card.write_text(_card_with_section(card.read_text(encoding="utf-8"), old, new, changed, graph_changed))
    return {"changed": changed, "graphChanged": graph_changed}


def _write_onnxruntime_parity(onnx_path: Path, dest: Path, meta: dict, parity_input, params: dict) -> None:
    import onnxruntime as ort

    pl = int(meta.get("padLeft", meta["pad"]))
    pr = int(meta.get("padRight", meta["pad"]))
    x = parity_input(**params, pad_left=pl, pad_right=pr)
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    y = sess.run([meta["onnx"]["output"]], {meta["onnx"]["input"]: x})[0]
    doc = {
        "comment": "x[n,t,c] = sin(A*t + B*c + C*n) + D*cos(E*t*((c mod 7) + 1)) in float64, cast to float32; "
                   "shape [N, T + padLeft + padRight, 223]; y = onnxruntime (CPU) on the graph as rewritten by "
                   "python -m training renormalise (the torch reference needs the checkpoint) [N, T, 91].",
        "reference": "onnxruntime",
        "padLeft": pl, "padRight": pr, "input": params,
        "inputShape": list(x.shape), "outputShape": list(y.shape),
        "output": [float(v) for v in y.reshape(-1)],
    }
    dest.write_text(json.dumps(doc, separators=(",", ":")) + "\n")


def _card_with_section(text: str, old: np.ndarray, new: np.ndarray, changed: list[int], graph_changed: bool) -> str:
    """MODEL_CARD.md with its "Input normalisation" section written (replaced when present)."""
    names = {}
    o = 0
    for name, n in INPUT_BLOCKS:
        for k in range(n):
            names[o + k] = name
        o += n
    per_block = {b: sum(1 for c in changed if names[c] == b) for b, _ in INPUT_BLOCKS}
    was_tiny = [c for c in changed if 0 < old[c] < 1e-3]
    lines = [
        CARD_HEADING,
        "",
        f"Every input channel's std is floored at {STD_FLOOR_FRACTION:g} x the median std of its block (p, q, r, s; "
        f"the median over the block's channels whose std is at least {STD_TYPICAL_MIN:g} x the block's largest), "
        f"and the normalised p and s channels are clamped to [-{CLIP_LIMIT:g}, {CLIP_LIMIT:g}] "
        "(training/normalisation.py; model.json `normalisation.stdFloor` and `normalisation.clip`).",
        "This bundle was trained before that rule and rewritten by `python -m training renormalise` **without "
        "retraining** (the weights are unchanged): "
        f"{len(changed)} channels' stds changed ({', '.join(f'{b} {n}' for b, n in per_block.items() if n)}): "
        f"{len(was_tiny)} with a std below 1e-3 (at most {max((old[c] for c in was_tiny), default=0):.2g}; noise "
        "around a value every training rig shares, so they carried no information) and the constant channels "
        "(stored as 1 before). "
        + ("The graph's own copy of the q and r normalisation changed too (parity.json is onnxruntime's output on "
           "the rewritten graph)." if graph_changed else
           "The q and r blocks, which the graph also holds, are unchanged, so the graph and parity.json are too."),
        "",
    ]
    section = "\n".join(lines)
    pattern = re.compile(rf"^{re.escape(CARD_HEADING)}\n.*?(?=^## |\Z)", re.S | re.M)
    if pattern.search(text):
        return pattern.sub(section + "\n", text, count=1).rstrip("\n") + "\n"
    # after the "## Model" section (before "## Training") when there is one, else at the end
    m = re.search(r"^## Training$", text, re.M)
    if m:
        return text[: m.start()] + section + "\n" + text[m.start():]
    return text.rstrip("\n") + "\n\n" + section


def main_renormalise(argv: list[str] | None = None) -> int:
    """``python -m training renormalise``; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m training renormalise",
                                 description="apply the input-normalisation rule to exported bundles (no retraining)")
    ap.add_argument("bundles", nargs="*", type=Path, default=[DEFAULT_BUNDLE], help="bundle folders (default: public/models/default)")
    args = ap.parse_args(argv)
    for b in args.bundles:
        try:
            rep = renormalise_bundle(b)
        except RenormaliseError as e:
            print(f"renormalise: {e}", file=sys.stderr)
            return 1
        print(f"renormalise: {b}: {len(rep['changed'])} channel stds changed; graph "
              f"{'rewritten' if rep['graphChanged'] else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main_renormalise())
