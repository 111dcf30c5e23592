"""The shipping rule of training/README.md (issue 11, item 6), applied to `npm run evaluate` reports.

    .venv/bin/python scripts/shipping_rule.py --today old=REPORT.json --candidate new=REPORT.json [...]
        [--json OUT.json] [--markdown OUT.md]

Every report must come from the same command on the same clips (the held-out folder of
`python -m training evalset`) with the methods `tdcn` and `copy`. For each model (``--today`` is the default
shipped before; each ``--candidate`` a new one) the six criteria are checked and printed with their numbers
and margins:

1. foot skate below the copy's (all pairs, cm/s);
2. ``foot_below_floor_frac`` at most the copy's + 0.02 (not measured when the report lacks it);
3. MSE_h long / MSE_h short at most 1.2;
4. uniform-scale error at most 0.005 heights (0.5 %);
5. cycle error no worse than ``--today``'s;
6. on no target preset more than 10 % more foot skate than the copy (the worst preset is reported).

The verdict: the best model by (criteria met, then lower foot skate) ships; a candidate replaces ``--today``
only if it is better by that order.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import results_json

FLOOR_MARGIN = 0.02
LONG_SHORT_MAX = 1.2
UNIFORM_MAX = 0.005
PRESET_SKATE_MAX = 1.10


def _num(x):
    return None if x is None else float(x)


def criteria(report: dict, today: dict | None) -> list[dict]:
    """The six criteria for the report's ``tdcn`` against its ``copy``: name, value, limit, ok, margin."""
    m = report.get("methods") or {}
    if "tdcn" not in m or "copy" not in m:
        raise ValueError("the report needs the methods tdcn and copy")
    t, c = m["tdcn"], m["copy"]
    out = []

    def add(name, value, limit, ok, how):
        out.append({"criterion": name, "value": value, "limit": limit, "ok": ok,
                    "margin": None if value is None or limit is None else value - limit, "how": how})

    skate, skate_copy = _num(t.get("foot_skate_cm_s")), _num(c.get("foot_skate_cm_s"))
    add("foot skate < copy (cm/s)", skate, skate_copy, skate is not None and skate < skate_copy, "all pairs")
    below = _num(t.get("foot_below_floor_frac"))
    below_copy = _num(c.get("foot_below_floor_frac"))
    lim = None if below_copy is None else below_copy + FLOOR_MARGIN
    add("foot_below_floor_frac <= copy + 0.02", below, lim, None if below is None or lim is None else below <= lim,
        "not in this report (the metric is issue 11 item 5)" if below is None else "source contact frames")
    short, long_ = _num(t.get("mse_h_short")), _num(t.get("mse_h_long"))
    ratio = None if not short else long_ / short
    add("MSE_h long / short <= 1.2", ratio, LONG_SHORT_MAX, ratio is not None and ratio <= LONG_SHORT_MAX, "against the copy")
    u = _num(t.get("uniform_scale_err"))
    add("uniform-scale error <= 0.005 H", u, UNIFORM_MAX, u is not None and u <= UNIFORM_MAX, "scales 0.5, 0.8, 1.25, 1.5")
    cyc = _num(t.get("cycle_err"))
    cyc_today = None if today is None else _num(((today.get("methods") or {}).get("tdcn") or {}).get("cycle_err"))
    add("cycle error <= today's", cyc, cyc_today, None if cyc_today is None else cyc is not None and cyc <= cyc_today,
        "today = the default shipped before issue 11, same clips")
    worst, worst_name = None, None
    for name, row in (report.get("per_target") or {}).items():
        if not name.startswith("preset:") or "tdcn" not in row or "copy" not in row:
            continue
        a, b = _num(row["tdcn"].get("foot_skate_cm_s")), _num(row["copy"].get("foot_skate_cm_s"))
        if a is None or not b:
            continue
        if worst is None or a / b > worst:
            worst, worst_name = a / b, name
    add("worst preset foot skate / copy <= 1.10", worst, PRESET_SKATE_MAX,
        worst is not None and worst <= PRESET_SKATE_MAX, f"worst: {worst_name}")
    return out


def score(rows: list[dict], report: dict) -> tuple:
    met = sum(1 for r in rows if r["ok"])
    skate = float((report["methods"]["tdcn"]).get("foot_skate_cm_s") or float("inf"))
    return (met, -skate)


def _fmt(x) -> str:
    if x is None:
        return "-"
    return f"{x:.4g}"


def markdown(results: dict, verdict: dict) -> str:
    names = list(results)
    lines = ["| criterion | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    crit = [r["criterion"] for r in results[names[0]]["criteria"]]
    for i, c in enumerate(crit):
        cells = []
        for n in names:
            r = results[n]["criteria"][i]
            mark = "n/a" if r["ok"] is None else ("pass" if r["ok"] else "FAIL")
            cells.append(f"{_fmt(r['value'])} (limit {_fmt(r['limit'])}): {mark}")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    lines.append("| criteria met | " + " | ".join(f"{results[n]['met']} of 6" for n in names) + " |")
    lines += ["", f"Verdict: **{verdict['ship']}** ships ({verdict['why']})."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--today", required=True, metavar="NAME=REPORT", help="the default shipped before, its report")
    ap.add_argument("--candidate", action="append", default=[], metavar="NAME=REPORT", help="a new model's report")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--markdown", type=Path, default=None)
    args = ap.parse_args(argv)
    specs = [args.today] + args.candidate
    reports = {}
    for spec in specs:
        name, _, path = spec.partition("=")
        if not name or not path:
            print(f"shipping_rule: want NAME=REPORT.json, got '{spec}'", file=sys.stderr)
            return 2
        try:
            reports[name] = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as e:
            print(f"shipping_rule: {path}: {e}", file=sys.stderr)
            return 1
    today_name = args.today.partition("=")[0]
    results = {}
    for name, rep in reports.items():
        try:
            rows = criteria(rep, reports[today_name])
        except ValueError as e:
            print(f"shipping_rule: {name}: {e}", file=sys.stderr)
            return 1
        results[name] = {"criteria": rows, "met": sum(1 for r in rows if r["ok"]), "score": score(rows, rep),
                         "clips": len(rep.get("sources") or []), "pairs": (rep["methods"]["tdcn"]).get("pairs"),
                         "sources": (rep.get("options") or {}).get("sources")}
    best = max(results, key=lambda n: results[n]["score"])
    if best == today_name:
        why = f"no candidate is better than {today_name} by the rule's measures"
    else:
        why = f"{results[best]['met']} of 6 criteria met vs {results[today_name]['met']} for {today_name}" \
            if results[best]["met"] != results[today_name]["met"] else "as many criteria met, lower foot skate"
    verdict = {"ship": best, "why": why, "allCriteriaMet": results[best]["met"] == 6}
    text = markdown(results, verdict)
    print(text)
    if args.markdown:
        args.markdown.write_text(text)
    if args.json:
        results_json.write(args.json, {"results": results, "verdict": verdict})
    return 0


if __name__ == "__main__":
    sys.exit(main())
