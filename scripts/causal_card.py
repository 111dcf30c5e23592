"""The "Causal (A5) and its shipping rule" section of public/models/causal/MODEL_CARD.md, from the committed
rule table (docs/results/rule-causal.{md,json}: scripts/shipping_rule.py over every snapshot of the causal run,
plain and self-referenced, with the shipped default as the reference) and the paper-protocol evaluations of the
causal and default bundles (docs/results/evaluate-causal.json, docs/results/evaluate-selfref-default.json).

    .venv/bin/python scripts/causal_card.py      (from the repository root; rewrites the section in place)
"""

import json
import sys
from pathlib import Path

CARD = Path("public/models/causal/MODEL_CARD.md")
HEADING = "## Causal (A5) and its shipping rule"


def _all(path: str) -> dict:
    return json.loads(Path(path).read_text())["summary"]["scenarios"]["all"]["network"]


def section() -> str:
    rule = Path("docs/results/rule-causal.md").read_text().strip()
    table = "\n".join(ln for ln in rule.splitlines() if not ln.startswith("Verdict:")).strip()
    c, d = _all("docs/results/evaluate-causal.json"), _all("docs/results/evaluate-selfref-default.json")
    g = lambda x: "-" if x is None else f"{x:.3g}"  # noqa: E731
    return "\n".join([
        HEADING, "",
        "Output frame t sees input frames t-80..t (model.json `causal`, `padLeft` 80, `padRight` 0): the stream "
        "retargeter runs it with no lookahead and one network frame per push (`createStreamRetargeter({ bundle, "
        "source, target, lookahead: 0 })`, `tdcn-retarget stream --model causal`, the page's *Live* mode). It is "
        "`training/configs/cpu_causal.json` (cpu.json with `model.causal: true`), trained from scratch for 6012 steps "
        "with a snapshot every 1000, each measured plain and self-referenced by `bash scripts/heldout-eval-bundle.sh "
        "training/runs/cpu_causal/checkpoint-S.pt OUT --config training/configs/cpu_causal.json` (the held-out clips, "
        "targets and frames of the default's reports) and scored by `scripts/shipping_rule.py` with the shipped "
        "default as criterion 5's reference. The rule (training/README.md, 'The causal bundle', written before the "
        "run): the snapshot meeting the most criteria ships, ties to the lower foot skate. Two meet all six, 2000 "
        "and 5000 steps self-referenced; 2000 has the lower foot skate (10.77 against 10.97 cm/s) and ships:", "",
        table, "",
        "Against the centred default on the paper's protocol (`python -m training evaluate --model DIR`, all "
        f"pairs): MSE_h short {g(c.get('mseShort'))} / long {g(c.get('mseLong'))} against {g(d.get('mseShort'))} / "
        f"{g(d.get('mseLong'))}; foot skate {g(c.get('footSkateCmPerSecond'))} against "
        f"{g(d.get('footSkateCmPerSecond'))} cm/s; cycle {g(c.get('cycle'))} against {g(d.get('cycle'))}. The "
        "paper's A5 row (Table 4, all scenarios) is 2.80 short / 3.71 long against 2.45 / 2.48 for the full model, "
        "measured against Mixamo's retarget; here the reference is the copy (docs/RESULTS.md), so only the ratios "
        "compare.", "",
    ])


def with_section(card: str, text: str) -> str:
    """The card with the section replaced (or inserted before "## Training" when absent)."""
    lines = card.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if ln.strip() == HEADING), None)
    if start is None:
        at = next(i for i, ln in enumerate(lines) if ln.strip() == "## Training")
        return "".join(lines[:at]) + text + "\n" + "".join(lines[at:])
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    return "".join(lines[:start]) + text + "\n" + "".join(lines[end:])


def main() -> int:
    CARD.write_text(with_section(CARD.read_text(), section()))
    print(f"causal_card: wrote the section of {CARD}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
