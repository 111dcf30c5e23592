"""Write docs/RESULTS.md: the paper's protocol (docs/ARCHITECTURE.md, "Evaluation protocol") on the training data's splits,
for the default model and the height-loss ablation (A3), laid out like the paper's Table 4.

    .venv/bin/python scripts/results.py --default public/models/default \
        --ablation training/runs/cpu_no_height/last.pt [--report report.json] [--out docs/RESULTS.md]

``--default`` / ``--ablation``: a model folder (model.json + model.onnx, run with onnxruntime) or a training
checkpoint (``*.pt``, run with torch). Each is evaluated with ``python -m training evaluate`` (training/evaluate.py,
the same code and split the training used) and its JSON is kept in ``--json-dir`` (default docs/results/) so the
page can be rebuilt without re-running: ``--default-json FILE`` / ``--ablation-json FILE`` take such files instead.
``--report`` adds the any-folder evaluation of ``npm run evaluate`` (network, copy, three.js) and its figures.
``--paper-table FILE`` (JSON, see ``PAPER_TABLE_FORMAT``) adds the paper's own Table 4 figures for reference;
without it the page says they are not reproduced (they could not be retrieved reliably when this was written).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "scripts"))
import results_json  # noqa: E402  (scripts/ is no package)
SCENARIOS = [
    ("seen motion / seen skeleton", "seen motion, seen skeleton"),
    ("seen motion / unseen skeleton", "seen motion, unseen skeleton"),
    ("unseen motion / seen skeleton", "unseen motion, seen skeleton"),
    ("unseen motion / unseen skeleton", "unseen motion, unseen skeleton"),
]
PAPER_TABLE_FORMAT = """{"source": "Kim et al. 2020, Table 4 (page, version)", "note": "...",
 "rows": {"<method name>": {"seen motion / seen skeleton": {"short": n, "long": n}, ...}}}"""


def f(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1e4 or a < 1e-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def rel(p: Path | str) -> str:
    try:
        return str(Path(p).resolve().relative_to(REPO))
    except ValueError:
        return str(p)


def model_info(spec: Path, evaluation: dict | None = None) -> dict:
    """Name, steps, loss weights and width of a model folder or checkpoint (best effort). A checkpoint that is no
    longer on disk (training/runs is not in the repository) is described by its run's config,
    training/configs/<run>.json, and the steps its evaluation JSON recorded."""
    info: dict = {"path": rel(spec)}
    cfg_file = REPO / "training" / "configs" / f"{spec.parent.name}.json"
    try:
        if spec.suffix == ".pt" and not spec.exists() and cfg_file.exists():
            cfg = json.loads(cfg_file.read_text())
            info.update(name=cfg.get("name", spec.parent.name), steps=(evaluation or {}).get("steps"), config=cfg)
        elif spec.is_dir():
            meta = json.loads((spec / "model.json").read_text())
            tr = meta.get("training", {}) or {}
            cfg = tr.get("config", {}) or {}
            info.update(name=meta.get("name"), steps=tr.get("steps"), note=tr.get("note"), config=cfg,
                        codeVersion=tr.get("codeVersion"))
        else:
            import torch

            ck = torch.load(str(spec), map_location="cpu", weights_only=False)
            cfg = ck.get("config", {}) or {}
            info.update(name=cfg.get("name", spec.stem), steps=int(ck.get("step", 0)), config=cfg)
    except Exception as e:  # noqa: BLE001 - describe what we can
        info["error"] = str(e)
    cfg = info.get("config") or {}
    info["width"] = (cfg.get("model") or {}).get("width", cfg.get("width"))
    info["heightWeight"] = ((cfg.get("loss") or {}).get("weights") or {}).get("height")
    info["batch"] = (cfg.get("train") or {}).get("batch_size")
    info["untrained"] = info.get("steps") == 0 or "untrained" in str(info.get("note", "")).lower()
    return info


def run_evaluate(spec: Path, out: Path, extra: list[str]) -> dict:
    flag = "--model" if spec.is_dir() else "--checkpoint"
    cmd = [sys.executable, "-m", "training", "evaluate", flag, str(spec), "--out", str(out), *extra]
    print("results: " + " ".join(cmd), file=sys.stderr, flush=True)
    r = subprocess.run(cmd, cwd=REPO, env={**os.environ, "OMP_WAIT_POLICY": "PASSIVE"})
    if r.returncode != 0:
        raise SystemExit(f"results: `{' '.join(cmd)}` failed with exit {r.returncode}")
    evaluation = json.loads(out.read_text())
    results_json.write(out, evaluation)  # kept in docs/results: one line per row
    return evaluation


def scen(ev: dict, name: str, who: str, key: str):
    e = ev["summary"]["scenarios"].get(name)
    if not e:
        return None
    if who == "source":
        return e.get("sourceSkateCmPerSecond")
    return (e.get(who) or {}).get(key)


def uniform_by_motion(ev: dict, who: str) -> dict:
    motion = {s["name"]: s["motion"] for s in ev["sources"]}
    out = {}
    for m in ("seen", "unseen", "all"):
        v = [u[who] for u in ev["uniform"] if who in u and u[who] is not None and (m == "all" or motion.get(u["source"]) == m)]
        out[m] = sum(v) / len(v) if v else None
    return out


def budget_section(budgets: list[tuple[str, dict, dict]]) -> list[str]:
    """Default vs A3 at each training budget (all pairs): does the height loss matter more with training?"""
    c = budgets[0][1]["summary"]["scenarios"]["all"]["copy"]
    L = ["## Default and A3 at each training budget", "",
         "The same evaluation (all pairs of the paper protocol) of the default model and the A3 ablation at every "
         "budget both were trained to (side by side, one core each). The copy baseline does not depend on training: "
         f"foot skate {f(c.get('footSkateCmPerSecond'))} cm/s, smoothness {f(c.get('smoothness'))}.", "",
         "| steps | model | MSE_h short | MSE_h long | foot skate cm/s | cycle err | smoothness | uniform-scale err |",
         "|---:|---|---:|---:|---:|---:|---:|---:|"]
    for label, d, a in budgets:
        for name, ev in (("default", d), ("A3 (no height loss)", a)):
            n = ev["summary"]["scenarios"]["all"]["network"]
            uni = uniform_by_motion(ev, "network")["all"]
            L.append(f"| {label} | {name} | {f(n.get('mseShort'))} | {f(n.get('mseLong'))} | "
                     f"{f(n.get('footSkateCmPerSecond'))} | {f(n.get('cycle'))} | {f(n.get('smoothness'))} | {f(uni)} |")
    L.append("")
    return L


def markdown(default: dict, ablation: dict | None, dinfo: dict, ainfo: dict | None, report: dict | None,
             paper: dict | None, command: str, jsons: list[str], max_frames: int | None = None,
             budgets: list[tuple[str, dict, dict]] | None = None, rule: str | None = None,
             notes: list[str] | None = None, ablations: str | None = None,
             ablation_notes: list[str] | None = None, causal: dict | None = None,
             cinfo: dict | None = None) -> str:
    L: list[str] = []
    L += ["# Results", "",
          f"Generated by `{command}` on {_dt.date.today().isoformat()} (scripts/results.py; do not edit by hand). "
          f"The numbers come from `python -m training evaluate` (training/evaluate.py, training/metrics.py), kept in "
          f"{', '.join(f'`{j}`' for j in jsons)}.", ""]
    dry = dinfo.get("untrained") or (ainfo or {}).get("untrained")
    if dry:
        L += ["> **Dry run with an untrained test model**: the network rows below are meaningless (random weights). "
              "Regenerate this page with the trained default model and the A3 ablation: `.venv/bin/python scripts/results.py "
              "--default public/models/default --ablation <A3 model folder or checkpoint> --report report.json`.", ""]
    if max_frames:
        L += [f"> Quick run: every source clip was cut to its first {max_frames} frames (`--max-frames`).", ""]

    def describe(i: dict, label: str) -> str:
        g = lambda k: "?" if i.get(k) is None else i.get(k)  # noqa: E731
        return (f"- **{label}**: `{i['path']}` ({g('name')}, {g('steps')} steps, width {g('width')}, "
                f"batch {g('batch')}, height-loss weight {g('heightWeight')})")

    L += ["## Models", "", describe(dinfo, "TDCN (default)")]
    if ainfo:
        L.append(describe(ainfo, "TDCN without the height loss (A3)"))
        if dinfo.get("steps") is not None and ainfo.get("steps") is not None and dinfo.get("steps") != ainfo.get("steps"):
            L.append(f"- note: the two models were trained for different numbers of steps ({dinfo.get('steps')} vs {ainfo.get('steps')}); the ablation is only fair at the same budget.")
    if cinfo:
        L.append(describe(cinfo, "TDCN causal (A5)"))
    L += ["", "Split (training config `data.split`, training/data.py `split_clips`): " + json.dumps(default.get("split")), "",
          "Sources: seen motion = the first 600 frames of every training segment; unseen motion = the held-back tails of "
          "the LAFAN1 clips, CMU 01_03, the Rigify clip (test3.bvh) and the clips fetched only for evaluation "
          "(Boxing_Toes.bvh). Targets: seen skeleton = the training skeletons other than the source's own; unseen "
          "skeleton = the Rigify rig and two proportion changes outside the training range.", ""]

    # --- Table 4 layout
    L += ["## MSE_h in the layout of the paper's Table 4", "",
          "MSE_h (cm) of the world joint positions against the copy reference, divided by the target's height, "
          "first-frame root aligned; short = 120-frame windows, long = the whole clip (docs/ARCHITECTURE.md). Here the "
          "reference is the copy retarget itself (docs/ARCHITECTURE.md: for rigs in one shared rest pose it is what Mixamo's "
          "ground truth is), so copy is 0 by definition and the network rows measure how far the network moves away "
          "from the classical answer, not an error against an independent ground truth.", ""]
    head = "| method | " + " | ".join(f"{lab} short | {lab} long" for _, lab in SCENARIOS) + " | all short | all long |"
    L += [head, "|---|" + "---:|" * (2 * len(SCENARIOS) + 2)]
    rows = [("Copy (reference)", default, "copy"), ("TDCN (default)", default, "network")]
    if ablation:
        rows.append(("TDCN without height loss (A3)", ablation, "network"))
    if causal:
        rows.append(("TDCN causal (A5)", causal, "network"))
    for label, ev, who in rows:
        cells = []
        for name, _ in SCENARIOS + [("all", "all")]:
            cells += [f(scen(ev, name, who, "mseShort")), f(scen(ev, name, who, "mseLong"))]
        L.append(f"| {label} | " + " | ".join(cells) + " |")
    L += ["", "Pairs per scenario: " + ", ".join(
        f"{lab} {default['summary']['scenarios'].get(name, {}).get('pairs', 0)}" for name, lab in SCENARIOS) + ".", ""]
    if causal:
        c_all = causal["summary"]["scenarios"]["all"]["network"]
        d_all = default["summary"]["scenarios"]["all"]["network"]
        ratio = lambda a, b: "?" if not a or not b else f"{a / b:.2f}"  # noqa: E731
        L += ["A5 (causal convolutions: output frame t sees frames t-80..t) against the centred default, all pairs: "
              f"MSE_h short {f(c_all.get('mseShort'))} vs {f(d_all.get('mseShort'))} "
              f"({ratio(c_all.get('mseShort'), d_all.get('mseShort'))}x), long {f(c_all.get('mseLong'))} vs "
              f"{f(d_all.get('mseLong'))} ({ratio(c_all.get('mseLong'), d_all.get('mseLong'))}x); foot skate "
              f"{f(c_all.get('footSkateCmPerSecond'))} vs {f(d_all.get('footSkateCmPerSecond'))} cm/s; cycle "
              f"{f(c_all.get('cycle'))} vs {f(d_all.get('cycle'))}. The paper's Table 4 (all scenarios): A5 2.80 short / "
              "3.71 long against 2.45 / 2.48 for the full model (1.14x / 1.50x), against Mixamo's retarget as the "
              "reference (see the paper's table below), so only the ratios compare.", ""]

    # --- other metrics
    L += ["## Foot skate, cycle, smoothness", "",
          "Foot skate: mean horizontal speed (cm/s) of the output's foot and toe joints over the frames where the "
          "source's same joint is in contact; the source's own skate is the floor of what any method can reach. Cycle: "
          "A -> B -> A, RMS / H(A). Smoothness: mean joint acceleration of the output over the source's (1 = as "
          "smooth).", ""]
    L += ["| scenario | source skate | copy skate | TDCN skate | " + ("A3 skate | " if ablation else "") +
          "TDCN cycle | " + ("A3 cycle | " if ablation else "") + "copy smooth. | TDCN smooth. |" + (" A3 smooth. |" if ablation else ""),
          "|---|" + "---:|" * (6 + (3 if ablation else 0))]
    for name, lab in SCENARIOS + [("all", "all")]:
        c = [f(scen(default, name, "source", "")), f(scen(default, name, "copy", "footSkateCmPerSecond")),
             f(scen(default, name, "network", "footSkateCmPerSecond"))]
        if ablation:
            c.append(f(scen(ablation, name, "network", "footSkateCmPerSecond")))
        c.append(f(scen(default, name, "network", "cycle")))
        if ablation:
            c.append(f(scen(ablation, name, "network", "cycle")))
        c += [f(scen(default, name, "copy", "smoothness")), f(scen(default, name, "network", "smoothness"))]
        if ablation:
            c.append(f(scen(ablation, name, "network", "smoothness")))
        L.append(f"| {lab} | " + " | ".join(c) + " |")
    L.append("")
    L += ["Uniform-scale error (target = the source skeleton x s, exact answer known; RMS / H, mean over s in "
          "0.5, 0.8, 1.25, 1.5):", "",
          "| sources | copy | TDCN |" + (" A3 |" if ablation else ""), "|---|---:|---:|" + ("---:|" if ablation else "")]
    ud, uc = uniform_by_motion(default, "network"), uniform_by_motion(default, "copy")
    ua = uniform_by_motion(ablation, "network") if ablation else None
    for m in ("seen", "unseen", "all"):
        L.append(f"| {m} motion | {f(uc[m])} | {f(ud[m])} |" + (f" {f(ua[m])} |" if ua else ""))
    L.append("")

    # --- ablation
    if ablation:
        L += ["## Height-loss ablation (A3)", "",
              "The paper's main claim is that the height loss (Eq. 9-17) makes the retargeted root trajectory and the "
              "feet follow the target's size. Differences below are TDCN (default) vs TDCN without height loss, all "
              "pairs (negative = the default model is lower):", ""]
        a, d = ablation["summary"]["scenarios"]["all"]["network"], default["summary"]["scenarios"]["all"]["network"]
        for key, lab in (("mseShort", "MSE_h short"), ("mseLong", "MSE_h long"), ("footSkateCmPerSecond", "foot skate cm/s"),
                         ("cycle", "cycle error"), ("smoothness", "smoothness")):
            dv, av = d.get(key), a.get(key)
            if dv is None or av is None:
                continue
            pct = f" ({100 * (dv - av) / av:+.0f}%)" if av else ""
            L.append(f"- {lab}: {f(dv)} vs {f(av)}{pct}")
        L += ["", "Read with care: the models were trained on two CPU cores for a few thousand steps on five clips, "
              "far from the paper's budget (Mixamo, batch 128, 1024 channels); a difference of a few percent is within "
              "what another seed could give.", ""]

    if budgets:
        L += budget_section(budgets)

    # --- paper
    if rule:
        L += ["## The shipping rule (issue 11) on clips not used in training", "",
              "The rule of training/README.md, checked by `scripts/shipping_rule.py` on `npm run evaluate` reports of "
              "the same held-out clips (`python -m training evalset`), every target (presets, the other clips' rigs, "
              "uniform scales, proportion changes):", "", rule.strip(), ""]
        for n in notes or []:
            L += [n, ""]
    if ablations:
        L += ["## Ablations of the issue-11 switches on clips not used in training", "",
              "Each switch of the default config turned off in a run of its own from scratch, compared with the default "
              "run at the same step, by the criteria of the shipping rule on the same held-out clips and targets "
              "(`scripts/heldout-eval.sh` per checkpoint, then `scripts/shipping_rule.py`; the first column is the "
              "model shipped before issue 11, which criterion 5 compares against):", "",
              # the rule's verdict line is about shipping, not about the ablation: left out
              "\n".join(ln for ln in ablations.strip().splitlines() if not ln.startswith("Verdict:")).strip(), ""]
        for n in ablation_notes or []:
            L += [n, ""]
    L += ["## The paper's own figures", ""]
    if paper:
        L += [f"From {paper.get('source', 'the paper')}. {paper.get('note', '')}", "",
              "**Not comparable one to one**: the paper trains and tests on Mixamo characters, whose ground truth is "
              "Mixamo's own retarget; here the data are mocap clips (LAFAN1, CMU, FreeMoCap, Bandai Namco: the model "
              "cards list them) and the reference is the copy retarget, so our MSE_h measures how far the network "
              "moves from the copy, not an error against a ground truth. Our own figures in the same layout are in "
              "the table above.", ""]
        L += [head, "|---|" + "---:|" * (2 * len(SCENARIOS) + 2)]
        for label, r in paper.get("rows", {}).items():
            cells = []
            for name, _ in SCENARIOS + [("all", "all")]:
                e = r.get(name) or (r.get("average", {}) if name == "all" else {})
                cells += [f(e.get("short")), f(e.get("long"))]
            L.append(f"| {label} | " + " | ".join(cells) + " |")
        L.append("")
    else:
        L += ["Not reproduced here. The paper (Kim, Park, Kwon and Han, Computer Graphics Forum 39(2), Eurographics 2020) "
              "reports MSE_h for seen/unseen motion x seen/unseen character in its Table 4, on Mixamo test characters with "
              "Mixamo's own retarget as ground truth. When this page was written the table's text could not be retrieved "
              "from a reliable copy of the paper, and numbers are not quoted from memory; add them with "
              "`--paper-table FILE` (format in scripts/results.py). Even then they are **not comparable one to one**: "
              "other data (Mixamo vs five mocap clips), another ground truth (Mixamo's retarget vs the copy), another "
              "training budget.", ""]

    # --- any-folder evaluation
    if report:
        L += ["## Any folder of BVH files: network, copy and three.js (`npm run evaluate`)", "",
              f"Sources: {', '.join(s['file'] for s in report.get('sources', []))}; targets: "
              f"{', '.join(t['name'] for t in report.get('targets', []))}. Methods: `tdcn` (the network), `copy`, `three` "
              "(three.js `SkeletonUtils.retargetClip`, names mapped, hip scaled by the hip-height ratio) and "
              "`three-aligned` (the same with `localOffsets` correcting the rest-pose difference); `tdcn-clean` and "
              "`copy-clean` are those outputs after the library's optional contact-aware foot clean-up (`cleanFeet`: "
              "pinned contacts, floor, two-bone leg IK; not part of the paper; docs/ARCHITECTURE.md). MSE_h pose: every "
              "frame's root moved onto the copy's, so drift of the root trajectory is left out (a diagnostic).", ""]
        m = report.get("model") or {}
        mf = (report.get("options") or {}).get("maxFrames")
        if mf:
            L += [f"> Quick run: every source clip was cut to its first {mf} frames.", ""]
        if m.get("untrained"):
            L += ["> This report was made with an untrained model: the `tdcn` row is meaningless.", ""]
        L += ["| method | pairs | MSE_h short | MSE_h long | MSE_h pose | foot skate cm/s (source) | uniform-scale err | cycle err | smoothness |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for name, s in report.get("methods", {}).items():
            L.append(f"| {name} | {s.get('pairs')} | {f(s.get('mse_h_short'))} | {f(s.get('mse_h_long'))} | {f(s.get('mse_h_pose'))} | "
                     f"{f(s.get('foot_skate_cm_s'))} ({f(s.get('foot_skate_source_cm_s'))}) | {f(s.get('uniform_scale_err'))} | "
                     f"{f(s.get('cycle_err'))} | {f(s.get('smoothness'))} |")
        L += ["", "Contacts and knees (docs/ARCHITECTURE.md, \"Metric definitions\"; target floor = the source's floor x the "
              "hip-height ratio; max = the worst (clip, target) pair):", "",
              "| method | foot penetration cm mean / max | below floor frac mean / max | contact height err cm | knee pop deg (source) | knee pop / source mean / max |",
              "|---|---:|---:|---:|---:|---:|"]
        for name, s in report.get("methods", {}).items():
            L.append(f"| {name} | {f(s.get('foot_penetration_cm'))} / {f(s.get('foot_penetration_max_cm'))} | "
                     f"{f(s.get('foot_below_floor_frac'))} / {f(s.get('foot_below_floor_frac_max'))} | {f(s.get('contact_height_err_cm'))} | "
                     f"{f(s.get('knee_pop_deg'))} ({f(s.get('knee_pop_source_deg'))}) | {f(s.get('knee_pop_ratio'))} / {f(s.get('knee_pop_ratio_max'))} |")
        per = report.get("per_target") or {}
        names = list(report.get("methods", {}).keys())
        if per:
            L += ["", "Per target (mean over the clips; MSE_h short / long, foot skate cm/s):", "",
                  "| target | " + " | ".join(f"{m} MSE_h | {m} skate" for m in names) + " |",
                  "|---|" + "---:|---:|" * len(names)]
            for t, v in per.items():
                L.append(f"| {t} | " + " | ".join(
                    (f"{f(v[m].get('mse_h_short'))} / {f(v[m].get('mse_h_long'))} | {f(v[m].get('foot_skate_cm_s'))}" if m in v else "- | -")
                    for m in names) + " |")
        if report.get("skipped"):
            L += ["", "Skipped: " + "; ".join(f"{s['file']}{' -> ' + s['target'] if s.get('target') else ''}"
                                                 f"{' (' + s['method'] + ')' if s.get('method') else ''}: {s['reason']}" for s in report["skipped"])]
        L.append("")
    figs = [("eval-root-trajectories.png", "Root trajectories, top view (the paper's Figure 5b): source, copy, network and three.js on a few clips."),
            ("eval-foot-height.png", "Foot height over time with the source's contact frames shaded."),
            ("eval-per-joint-error.png", "Per-joint MSE_h against the copy reference.")]
    present = [(p, t) for p, t in figs if (REPO / "docs" / p).exists()]
    if present:
        src = ((report or {}).get("options") or {}).get("sources", "DIR")
        L += ["## Figures", "", f"Made by `npm run evaluate -- --sources {src} --out docs/results/report.json --plots docs` "
              "(tools/eval/plots.py draws them from the report's series).", ""]
        for p, t in present:
            L += [f"![{t}]({p})", "", t, ""]

    L += ["## Command", "", "```sh", command, "```", "",
          "Without `--default-json` / `--ablation-json` the two evaluations are run again (`python -m training evaluate`, "
          "a few seconds each here) and their JSON is written to docs/results/. "
          "`npm run evaluate -- --sources DIR --out docs/results/report.json --plots docs` makes the any-folder report and "
          "the figures (README.md, \"Evaluation\").", ""]
    return "\n".join(L)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--default", type=Path, default=REPO / "public" / "models" / "default", help="default model folder or checkpoint")
    ap.add_argument("--ablation", type=Path, default=None, help="A3 (no height loss) model folder or checkpoint")
    ap.add_argument("--default-json", type=Path, default=None, help="an existing `training evaluate` JSON for the default model")
    ap.add_argument("--ablation-json", type=Path, default=None, help="an existing `training evaluate` JSON for A3")
    ap.add_argument("--report", type=Path, default=None, help="report.json of `npm run evaluate` to include")
    ap.add_argument("--paper-table", type=Path, default=None, help="the paper's Table 4 figures (JSON)")
    ap.add_argument("--budget", action="append", default=[], metavar="STEPS=DEFAULT_JSON,A3_JSON",
                    help="evaluations of the default and A3 runs at one budget (repeatable): a table across budgets")
    ap.add_argument("--rule", type=Path, default=None, help="the markdown of scripts/shipping_rule.py to include")
    ap.add_argument("--note", action="append", default=[], help="a paragraph under the shipping-rule table (repeatable)")
    ap.add_argument("--ablations", type=Path, default=None,
                    help="scripts/shipping_rule.py markdown of the ablation runs at a matched step")
    ap.add_argument("--ablation-note", action="append", default=[], help="a paragraph under the ablation table (repeatable)")
    ap.add_argument("--json-dir", type=Path, default=REPO / "docs" / "results")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "RESULTS.md")
    ap.add_argument("--causal", type=Path, default=None, help="the causal (A5) model folder or checkpoint")
    ap.add_argument("--causal-json", type=Path, default=None, help="an existing `training evaluate` JSON for A5")
    ap.add_argument("--max-frames", type=int, default=None, help="passed to training evaluate (quick runs)")
    ap.add_argument("--threads", type=int, default=1, help="passed to training evaluate")
    args = ap.parse_args(argv)
    extra = ["--threads", str(args.threads)] + (["--max-frames", str(args.max_frames)] if args.max_frames else [])
    args.json_dir.mkdir(parents=True, exist_ok=True)
    jsons = []
    if args.default_json:
        default = json.loads(args.default_json.read_text())
        jsons.append(rel(args.default_json))
    else:
        out = args.json_dir / "evaluate-default.json"
        default = run_evaluate(args.default, out, extra)
        jsons.append(rel(out))
    ablation = None
    if args.ablation_json:
        ablation = json.loads(args.ablation_json.read_text())
        jsons.append(rel(args.ablation_json))
    elif args.ablation:
        out = args.json_dir / "evaluate-a3.json"
        ablation = run_evaluate(args.ablation, out, extra)
        jsons.append(rel(out))
    causal = None
    if args.causal_json:
        causal = json.loads(args.causal_json.read_text())
        jsons.append(rel(args.causal_json))
    elif args.causal:
        out = args.json_dir / "evaluate-causal.json"
        causal = run_evaluate(args.causal, out, extra)
        jsons.append(rel(out))
    dinfo = model_info(args.default)
    ainfo = model_info(args.ablation, ablation) if args.ablation else None
    report = json.loads(args.report.read_text()) if args.report else None
    paper = json.loads(args.paper_table.read_text()) if args.paper_table else None
    budgets = []
    for spec in args.budget:
        label, _, files = spec.partition("=")
        parts = files.split(",")
        if not label or len(parts) != 2:
            raise SystemExit(f"results: --budget wants STEPS=DEFAULT_JSON,A3_JSON, got '{spec}'")
        budgets.append((label, json.loads(Path(parts[0]).read_text()), json.loads(Path(parts[1]).read_text())))
        jsons += [p for p in parts if p not in jsons]
    cmd = ".venv/bin/python scripts/results.py " + " ".join(a if " " not in a else repr(a) for a in (argv if argv is not None else sys.argv[1:]))
    rule = args.rule.read_text() if args.rule else None
    text = markdown(default, ablation, dinfo, ainfo, report, paper, cmd.strip(), jsons, args.max_frames, budgets,
                    rule, args.note, args.ablations.read_text() if args.ablations else None, args.ablation_note,
                    causal, model_info(args.causal, causal) if args.causal else None)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"results: wrote {rel(args.out)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
