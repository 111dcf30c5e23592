"""`python -m training evalset --config C --out DIR`: link the clips a config never trains on into one folder.

The folder is what `npm run evaluate -- --sources DIR` reads for the shipping rule (training/README.md): the
BVH files whose whole clip the config's ``data.split`` holds out (``val_whole``: unseen motion,
``unseen_skeleton``: unseen rigs) and the evaluation-only files of SOURCES.json (``use: eval-unseen``). Files
are symbolic links to where SOURCES.json records them (the mirror is read in place, never copied). A clip
only partly held out (``val_tail``) is not linked: part of it was trained on. ``--per-pattern N`` keeps the
first N files (sorted by name) of each glob pattern, so that the evaluation fits a time budget; the chosen
files are listed in ``DIR/EVALSET.json``. An AMC clip is linked into ``DIR/<its folder's name>/`` with the one
.asf of its folder beside it (the evaluation, like the library, pairs an .amc with the one .asf in its folder,
and CMU has one per subject).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import sys
from pathlib import Path

from .fetch import DEFAULT_DATA
from .prepare import _only_asf_in

__all__ = ["held_out_files", "main_evalset"]


def _sources(data_dir: Path) -> list[tuple[str, Path, str]]:
    """(file name, path, use) of every file in ``data_dir/SOURCES.json``."""
    src = Path(data_dir) / "SOURCES.json"
    if not src.is_file():
        raise FileNotFoundError(f"{src} is missing: run `python -m training fetch` first")
    doc = json.loads(src.read_text())
    return [(e["file"], Path(e["path"]) if e.get("path") else Path(data_dir) / e["file"], e.get("use", "train"))
            for e in doc.get("files", [])]


def held_out_files(config: dict, data_dir: Path, per_pattern: int | None = None,
                   skip: list[str] | None = None) -> list[tuple[str, Path, str]]:
    """(file name, path, why) of the files the config never trains on, in pattern order; names matching a
    ``skip`` glob are left out (to fit a time budget)."""
    split = config["data"]["split"]
    include = config["data"].get("include")
    files = sorted(_sources(data_dir), key=lambda t: t[0].lower())
    files = [f for f in files if not any(fnmatch.fnmatchcase(f[0].lower(), p.lower()) for p in skip or [])]
    out, seen = [], set()
    groups = [("unseen motion", split.get("val_whole") or []), ("unseen skeleton", split.get("unseen_skeleton") or [])]
    for why, patterns in groups:
        for pat in patterns:
            hits = [f for f in files if fnmatch.fnmatchcase(f[0].lower(), pat.lower())
                    or f[0].lower() == pat.lower() or Path(f[0]).stem.lower() == pat.lower()]
            if include:
                hits = [f for f in hits if any(fnmatch.fnmatchcase(f[0].lower(), p.lower()) for p in include)]
            for f in hits[: per_pattern or None]:
                if f[0] not in seen:
                    seen.add(f[0])
                    out.append((f[0], f[1], f"{why} ({pat})"))
    if not include:
        for f in files:
            if f[2] == "eval-unseen" and f[0] not in seen:
                seen.add(f[0])
                out.append((f[0], f[1], "evaluation only"))
    return out


def main_evalset(argv: list[str] | None = None) -> int:
    """``python -m training evalset``; returns the exit status."""
    from .train import load_config

    ap = argparse.ArgumentParser(prog="python -m training evalset", description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="training/configs/cpu.json")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="data folder with SOURCES.json (default .cache/data)")
    ap.add_argument("--out", type=Path, required=True, help="folder to fill with links (emptied of links first)")
    ap.add_argument("--per-pattern", type=int, default=None, help="at most N files per split pattern")
    ap.add_argument("--skip", action="append", default=[], help="leave out files matching this glob (repeatable)")
    args = ap.parse_args(argv)
    try:
        cfg = load_config(args.config)
        files = held_out_files(cfg, args.data, args.per_pattern, args.skip)
    except (OSError, ValueError, KeyError) as e:
        print(f"evalset: {e}", file=sys.stderr)
        return 1
    if not files:
        print(f"evalset: {args.config} holds out no whole file present in {args.data}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    for p in sorted(args.out.rglob("*")):
        if p.is_symlink():
            p.unlink()
    missing = [str(p) for _, p, _ in files if not p.is_file()]
    if missing:
        print(f"evalset: missing files: {', '.join(missing)}", file=sys.stderr)
        return 1
    for name, path, _ in files:
        if path.suffix.lower() != ".amc":
            os.symlink(path.resolve(), args.out / name)
            continue
        asf = _only_asf_in(path.parent)
        if asf is None:
            print(f"evalset: {path}: its folder has no single .asf skeleton", file=sys.stderr)
            return 1
        sub = args.out / path.parent.name
        sub.mkdir(exist_ok=True)
        os.symlink(path.resolve(), sub / name)
        if not (sub / asf.name).is_symlink():
            os.symlink(asf.resolve(), sub / asf.name)
    (args.out / "EVALSET.json").write_text(json.dumps(
        {"config": str(args.config), "perPattern": args.per_pattern, "skip": args.skip, "files": [{"file": n, "path": str(p), "why": w} for n, p, w in files]}, indent=1) + "\n")
    print(f"evalset: {len(files)} held-out files linked in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main_evalset())
