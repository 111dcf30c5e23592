"""MODEL_CARD.md of an exported bundle: use and licence, training data, model, training, validation metrics,
the shipping rule, retraining. Written from model.json, the run's log summary and the evaluation JSON, so the
card cannot drift from the numbers (``python -m training export`` calls ``build_model_card``).
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["build_model_card", "summary_paragraph", "rule_section"]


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


def summary_paragraph(steps: int, width, metrics: dict, ablation: dict | None, root_norm: str = "height") -> list[str]:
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
            f"(acceleration ratio {_fmt(net.get('smoothness'))} vs {_fmt(cp.get('smoothness'))}). "
            + ("Its root path follows the height ratio where the copy uses the hip-height ratio, which is most of "
               "the long-clip MSE_h (measured against the copy)." if root_norm == "height" else
               "Its root is measured in hip heights (root_norm hip), the ratio the copy scales the root by."))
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
    each with its number, limit and margin, the verdict and the notes (what was tried). ValueError when the
    file has no such model."""
    res = (rule.get("results") or {}).get(model)
    if res is None:
        raise ValueError(f"the shipping-rule JSON has no model '{model}' (it has {', '.join(rule.get('results') or {})})")
    lines = ["## The shipping rule (training/README.md)", "",
             f"Measured by `bash scripts/heldout-eval.sh CHECKPOINT REPORT` (`npm run evaluate` on the {res.get('clips')} "
             f"clips the training config holds out, linked by `python -m training evalset`; this run read them from "
             f"{res.get('sources')}; {res.get('pairs')} clip x target pairs), every target, and checked by "
             "`scripts/shipping_rule.py`:", "",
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
    """MODEL_CARD.md of a bundle: ``meta`` is its model.json, ``log`` the run's ``training_log_summary``,
    ``metrics`` a ``load_metrics`` summary (None: not measured), ``rule`` the lines of ``rule_section``."""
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
        *([f"- self-referenced (model.json `selfReference`, docs/ARCHITECTURE.md \"Self reference\"): second input "
           f"`{meta['onnx'].get('referenceInput', 's_ref')}` {meta['onnx'].get('referenceShape')} cm, the reference "
           "target; output = copy + D(x) - D(x_ref), the copy exactly onto the source's proportions; onnxruntime vs "
           f"torch {meta['onnx'].get('selfReferenceParityMaxAbsDiff', float('nan')):.2g}"]
          if meta.get("selfReference") else []),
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
        lines += summary_paragraph(t["steps"], m.get("width"), metrics, ablation, str(m.get("root_norm", "height")))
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
