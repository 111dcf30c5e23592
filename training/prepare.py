"""`python -m training prepare`: BVH files -> canonical clips at the model frame rate.

The mapping of a rig onto the canonical skeleton has one implementation, the TypeScript library's. Its output
is a data file, the canonical clip file (docs/ARCHITECTURE.md, "The canonical clip file": the boundary between
the two languages); this command reads that file, checks it and turns it into the trainer's prepared clip.
For each BVH file:
1. the TypeScript canonicaliser (`src/cli/main.ts canonical`, the same code the library and the page use)
   maps the rig onto the 22 canonical joints and writes the canonical clip file at the file's own fps;
2. the boundary check of that file: this package's own numpy BVH reader (training/bvh.py, written apart from
   the TypeScript reader on purpose) and FK (training/geometry/fk.py) read the BVH file itself; the canonical
   clip's FK must reproduce the file's world joint positions to 1e-3 cm for every mapped joint that is not
   below a `lossy` in-between joint and not below a joint whose per-frame position channels vary (those are
   replaced by their mean), and the file's `filePositions` must equal this reader's FK for every mapped joint.
   It catches a canonical clip file that does not say what its BVH file says (a reader or mapping bug, a
   changed format); nothing of the check goes into the output;
3. the clip is resampled to the model fps (slerp rotations, linear root; training/resample.py), the
   quaternions are normalised and standardised to w >= 0, and `<out>/<stem>.npz` is written
   (rotations (F, 22, 4) float32, root (F, 3) float32, offsets (22, 3) float32, fps, source);
4. `<out>/index.json` gets the per-file report.

ASF/AMC sources (e.g. the CMU database's own files): FILES may be AMC clips with `--asf SKEL.asf` (else the
one .asf in each clip's folder) or folders (`prepare /work/shared/data/cmu-asfamc`: every subject folder's
.amc clips with its .asf). The canonical command reads the pair (`canonical CLIP.amc --asf SKEL.asf`), and the
boundary check reads it again with training/asf.py (rotation matrices, written apart from src/asf/); same
tolerance as for BVH. AMC files store no frame rate: 120 fps (CMU's) is assumed. Every AMC clip is written to
`<out>/asfamc/<stem>.npz` (index.json key `asfamc/<stem>`): CMU's own clips share their names with the BVH
conversions (01_01.amc and 01_01.bvh are the same take on two rigs), and a config trains on them only with
`data.subfolders: ["asfamc"]` (training/data.py). Without FILES, the AMC clips of SOURCES.json (the mirror's
`cmu-asfamc/`, training/fetch.py) are prepared with the one .asf in each clip's folder.

Without FILES the files come from `<data>/SOURCES.json` (written by `fetch`): the training files go to
`<out>/`, the unseen evaluation clips (use `eval-unseen`, e.g. Boxing_Toes.bvh) to `<out>/eval/` so a loader
globbing `<out>/*.npz` never trains on them. Without SOURCES.json every `*.bvh` in `<data>` is a training file.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import copy
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .asf import AsfError, read_asf_amc
from .bvh import UNIT_SCALES, Bvh, BvhError, descendants, local_transforms, read_bvh
from .contract import CANONICAL
from .geometry.fk import forward_kinematics_np
from .geometry.quaternion import qnormalize_np, standardize_quaternion_np
from .resample import resample_clip, snap_fps

REPO = Path(__file__).resolve().parent.parent
DEFAULT_DATA = REPO / ".cache" / "data"
DEFAULT_OUT = REPO / "training" / "data" / "prepared"

#: Position check tolerance (cm).
TOLERANCE_CM = 1e-3
#: A non-root joint whose position channels move further than this from their mean (cm) makes itself and
#: everything below it "approximate" (the canonicaliser replaces per-frame translations by their mean).
TRANSLATION_STILL_CM = 1e-4


class PrepareError(RuntimeError):
    """A file could not be prepared (the canonicaliser failed, or its clip does not reproduce the file)."""


def canonical_skeleton() -> dict:
    """A fresh copy of the contract's canonical skeleton (contract/canonical.json)."""
    return copy.deepcopy(CANONICAL)


# ---------------------------------------------------------------------------------------------------------
# the TypeScript canonicaliser


def canonical_command(repo: Path = REPO) -> list[str]:
    """The command prefix that runs src/cli/main.ts, or PrepareError saying what is missing."""
    main_ts = repo / "src" / "cli" / "main.ts"
    if not main_ts.is_file():
        raise PrepareError(f"{main_ts} is missing: the TypeScript CLI (the `canonical` command) is not in this checkout")
    node = shutil.which("node")
    if node is None:
        raise PrepareError("node is not installed: prepare runs the TypeScript canonicaliser (install Node 20+, then `npm ci`)")
    tsx = repo / "node_modules" / "tsx" / "dist" / "cli.mjs"
    if not tsx.is_file():
        raise PrepareError(f"{tsx} is missing: run `npm ci` in {repo} first (prepare runs src/cli/main.ts through tsx)")
    return [node, str(tsx), str(main_ts), "canonical"]


def run_canonical(bvh_path: Path, out_json: Path, units: str | None = None, timeout: float = 900.0,
                  asf: Path | None = None) -> dict:
    """Run the TypeScript `canonical` command on one file (an AMC clip with its ``asf`` skeleton) and return the
    canonical clip file it wrote (docs/ARCHITECTURE.md, "The canonical clip file")."""
    cmd = canonical_command() + [str(bvh_path), "--out", str(out_json)]
    if asf is not None:
        cmd += ["--asf", str(asf)]
    if units:
        cmd += ["--units", units]
    try:
        r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise PrepareError(f"the canonical command timed out after {timeout:.0f} s") from e
    if r.returncode != 0 or not out_json.is_file():
        msg = (r.stderr or r.stdout or "").strip().splitlines()
        tail = "\n    ".join(msg[-8:]) if msg else f"exit status {r.returncode}"
        raise PrepareError(f"the canonical command failed:\n    {tail}")
    return json.loads(out_json.read_text())


def run_canonical_many(jobs: list[tuple[Path, Path | None]], out_dir: Path, units: str | None = None, workers: int = 0,
                       timeout: float = 7200.0) -> dict[Path, dict]:
    """Run the TypeScript `canonical FILE... --out-dir DIR --jobs N` once for many files: one Node process, N worker
    threads, so a file costs its canonicalisation and not a process start (about 0.9 s each before). ``jobs`` are
    (path, skeleton) pairs; an AMC clip takes the one .asf in its folder, so a pair whose skeleton is not that one,
    and files whose stems repeat (their canonical files would meet in DIR), are left out for `run_canonical`.
    Returns ``{path: {"ok": True, "out": Path} | {"ok": False, "error": str}}`` for the files it ran."""
    seen: dict[str, int] = {}
    for path, _ in jobs:
        seen[path.stem] = seen.get(path.stem, 0) + 1
    batch = [path for path, skel in jobs
             if seen[path.stem] == 1 and (skel is None or _only_asf_in(path.parent) == skel)]
    if not batch:
        return {}
    cmd = canonical_command() + [str(p) for p in batch] + ["--out-dir", str(out_dir), "--jobs", str(workers or os.cpu_count() or 1)]
    if units:
        cmd += ["--units", units]
    try:
        r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise PrepareError(f"the canonical command timed out after {timeout:.0f} s") from e
    results: dict[Path, dict] = {}
    by_name = {str(p): p for p in batch}
    for line in r.stdout.splitlines():
        try:
            doc = json.loads(line)
        except json.JSONDecodeError:
            continue
        path = by_name.get(doc.get("file", ""))
        if path is None:
            continue
        results[path] = {"ok": True, "out": Path(doc["out"])} if doc.get("ok") else {"ok": False, "error": doc.get("error", "failed")}
    if not results:
        msg = (r.stderr or r.stdout or "").strip().splitlines()
        raise PrepareError("the canonical command failed:\n    " + ("\n    ".join(msg[-8:]) if msg else f"exit status {r.returncode}"))
    return results


def _only_asf_in(folder: Path) -> Path | None:
    """The one .asf in ``folder`` (what the canonical command pairs an AMC with), or None."""
    found = sorted(folder.glob("*.asf")) + sorted(p for p in folder.glob("*.ASF") if p.suffix == ".ASF")
    return found[0] if len(found) == 1 else None


def precomputed_canonical(result: dict):
    """A ``canonical_fn`` for :func:`prepare_file` that returns what :func:`run_canonical_many` wrote for the file."""

    def canonical_fn(bvh_path: Path, out_json: Path, units: str | None = None, asf: Path | None = None) -> dict:
        if not result["ok"]:
            raise PrepareError(f"the canonical command failed:\n    {result['error']}")
        return json.loads(Path(result["out"]).read_text())

    return canonical_fn


def _prepare_job(args: tuple) -> tuple[int, dict | None, str | None]:
    """One file's check and resampling in a worker process: (k, entry, None) or (k, None, reason)."""
    k, path, out_dir, fps, units, tolerance, skel, pre = args
    try:
        if not path.is_file():
            raise PrepareError(f"{path} does not exist")
        fn = precomputed_canonical(pre) if pre is not None else run_canonical
        return k, prepare_file(path, out_dir, fps=fps, units=units, tolerance=tolerance, canonical_fn=fn, asf=skel), None
    except (PrepareError, BvhError, AsfError, OSError, ValueError, KeyError) as e:
        return k, None, str(e) if not isinstance(e, KeyError) else f"missing key {e} in the canonical JSON"


# ---------------------------------------------------------------------------------------------------------
# checking a canonical clip against the file


def _arr(doc: dict, key: str, shape: tuple) -> np.ndarray:
    if key not in doc:
        raise PrepareError(f"the canonical JSON has no '{key}'")
    a = np.asarray(doc[key], dtype=np.float64)
    try:
        return a.reshape(shape)
    except ValueError as e:
        raise PrepareError(f"the canonical JSON's '{key}' has {a.size} numbers, expected shape {shape}") from e


def canonical_arrays(doc: dict) -> dict:
    """The canonical clip file's flat arrays as float64 numpy arrays: ``offsets (J, 3)`` cm, ``rotations
    (F, J, 4)``, ``root (F, 3)`` cm, ``filePositions (F, J, 3)`` cm (None when absent), with ``joints``,
    ``parents`` ``(J,)`` and ``frames`` F."""
    joints = doc["joints"]
    J = len(joints)
    F = int(doc["frames"])
    out = {
        "joints": list(joints),
        "parents": np.asarray(doc["parents"], dtype=np.int64),
        "offsets": _arr(doc, "offsets", (J, 3)),
        "rotations": _arr(doc, "rotations", (F, J, 4)),
        "root": _arr(doc, "root", (F, 3)),
        "frames": F,
    }
    out["filePositions"] = _arr(doc, "filePositions", (F, J, 3)) if "filePositions" in doc else None
    return out


def file_positions(bvh: Bvh, position_channels: str = "auto") -> np.ndarray:
    """World positions ``(F, J, 3)`` (the reader's units, float64) of every joint of a BVH file, from its own
    channels (``bvh.local_transforms``; the root's translation is its world position)."""
    rotations, translations = local_transforms(bvh, position_channels)
    return forward_kinematics_np(bvh.parents, bvh.offsets, rotations, translations[:, 0], translations)[0]


def check_against_file(doc: dict, bvh) -> dict:
    """Compare the canonical clip with the BVH file's own FK. Returns the check report (errors in cm)."""
    # joints whose per-frame translations vary (replaced by their mean by the canonicaliser)
    _, trans = local_transforms(bvh)
    moving = []
    for j in range(1, bvh.joint_count):
        dev = np.abs(trans[:, j] - trans[:, j].mean(axis=0)).max() if bvh.frame_count else 0.0
        if dev > TRANSLATION_STILL_CM:
            moving.append((bvh.names[j], float(dev)))
    return check_positions(doc, bvh, file_positions(bvh), moving)


def check_positions(doc: dict, rig, file_pos: np.ndarray, moving: list[tuple[str, float]] = ()) -> dict:
    """Compare the canonical clip with the file's own world positions ``file_pos (F, J, 3)`` cm of the joints
    of ``rig`` (``names``, ``parents``, ``frame_count``, ``index(name)``: a BVH file, or an ASF/AMC pair read by
    training/asf.py); ``moving``: (joint, cm) of joints whose translations vary. Returns the check report."""
    bvh = rig
    c = canonical_arrays(doc)
    if c["frames"] != bvh.frame_count:
        raise PrepareError(f"the canonical clip has {c['frames']} frames, the file {bvh.frame_count}")
    canon = canonical_skeleton()
    if c["joints"] != canon["joints"] or list(c["parents"]) != canon["parents"]:
        raise PrepareError("the canonical JSON's joints/parents are not the canonical skeleton's")
    mapping = doc["report"]["mapping"]
    lossy = [e["joint"] for e in doc["report"].get("lossy", [])]
    approx: set[int] = set()
    for name in lossy:
        if name not in bvh.names:
            raise PrepareError(f"the report's lossy joint '{name}' is not a joint of the file")
        approx |= descendants(bvh.parents, bvh.index(name), include_self=False)
    for name, _ in moving:
        approx |= descendants(bvh.parents, bvh.index(name), include_self=True)
    pos = forward_kinematics_np(c["parents"], c["offsets"], c["rotations"], c["root"])[0]
    strict, loose = [], []
    for ci, cname in enumerate(c["joints"]):
        fname = mapping.get(cname)
        if fname is None:
            continue
        if fname not in bvh.names:
            raise PrepareError(f"the mapping names '{fname}' for {cname}, which is not a joint of the file")
        fj = bvh.index(fname)
        (loose if fj in approx else strict).append((ci, fj))

    def maxerr(pairs, a):
        if not pairs or a is None:
            return 0.0, None
        ci = [p[0] for p in pairs]
        fj = [p[1] for p in pairs]
        e = np.linalg.norm(a[:, ci] - file_pos[:, fj], axis=-1)
        k = np.unravel_index(np.argmax(e), e.shape) if e.size else (0, 0)
        return float(e.max()) if e.size else 0.0, c["joints"][ci[k[1]]] if e.size else None

    err_strict, worst_strict = maxerr(strict, pos)
    err_loose, worst_loose = maxerr(loose, pos)
    mapped = strict + loose
    err_tsfile, worst_tsfile = maxerr(mapped, c["filePositions"])
    return {
        "maxPositionErrorCm": err_strict,
        "worstJoint": worst_strict,
        "checkedJoints": [c["joints"][ci] for ci, _ in strict],
        "approximateJoints": [c["joints"][ci] for ci, _ in loose],
        "maxApproximateErrorCm": err_loose,
        "worstApproximateJoint": worst_loose,
        "movingTranslations": [{"joint": n, "maxDeviationCm": d} for n, d in moving],
        "filePositionsErrorCm": err_tsfile if c["filePositions"] is not None else None,
        "worstFilePositionsJoint": worst_tsfile,
    }


# ---------------------------------------------------------------------------------------------------------
# one file


def prepare_file(bvh_path: Path, out_dir: Path, fps: float = 30.0, units: str | None = None,
                 canonical_fn=run_canonical, tolerance: float = TOLERANCE_CM, asf: Path | None = None) -> dict:
    """Prepare one BVH file (or one AMC clip of the ASF skeleton ``asf``) into ``out_dir/<stem>.npz`` at ``fps``;
    returns its index.json entry (the boundary check's errors in cm). Raises PrepareError/BvhError/AsfError on
    failure. An AMC is checked against training/asf.py's reading of the pair (its own rotation-matrix FK)."""
    bvh_path = Path(bvh_path)
    out_dir = Path(out_dir)
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="tdcn-prepare-") as tmp:
        json_path = Path(tmp) / (bvh_path.stem + ".json")
        doc = canonical_fn(bvh_path, json_path, units) if asf is None else canonical_fn(bvh_path, json_path, units, asf=asf)
    t_canon = time.time() - t0
    scale = float(doc.get("scale", 1.0))
    if units is not None and abs(scale - UNIT_SCALES[units]) > 1e-9 * UNIT_SCALES[units]:
        raise PrepareError(f"asked for units '{units}' (scale {UNIT_SCALES[units]}), the canonical command used {scale}")
    if asf is None:
        bvh = read_bvh(bvh_path, scale=scale)
        check = check_against_file(doc, bvh)
    else:
        bvh = read_asf_amc(asf, bvh_path, scale=scale)
        check = check_positions(doc, bvh, bvh.positions)
    if check["maxPositionErrorCm"] > tolerance:
        raise PrepareError(
            f"the canonical clip does not reproduce the file: max world position error "
            f"{check['maxPositionErrorCm']:.3g} cm at {check['worstJoint']} (tolerance {tolerance} cm)"
        )
    if check["filePositionsErrorCm"] is not None and check["filePositionsErrorCm"] > tolerance:
        raise PrepareError(
            f"the TypeScript reader's filePositions differ from this reader's FK by "
            f"{check['filePositionsErrorCm']:.3g} cm at {check['worstFilePositionsJoint']} (tolerance {tolerance} cm)"
        )
    c = canonical_arrays(doc)
    fps_src = snap_fps(float(doc.get("fps") or getattr(bvh, "fps", 0.0)))
    rot, root = resample_clip(c["rotations"], c["root"], fps_src, float(fps))
    rot = standardize_quaternion_np(qnormalize_np(rot))
    offsets = c["offsets"].copy()
    offsets[0] = 0.0
    out_dir.mkdir(parents=True, exist_ok=True)
    npz = out_dir / f"{bvh_path.stem}.npz"
    np.savez_compressed(
        npz,
        rotations=rot.astype(np.float32),
        root=root.astype(np.float32),
        offsets=offsets.astype(np.float32),
        fps=np.float32(fps),
        source=np.array(bvh_path.name),
    )
    rep = doc.get("report", {})
    return {
        "source": bvh_path.name,
        **({"skeleton": str(asf)} if asf is not None else {}),
        "file": npz.name,
        "status": "ok",
        "units": doc.get("units"),
        "scale": scale,
        "fpsSource": fps_src,
        "fps": float(fps),
        "framesBefore": int(c["frames"]),
        "framesAfter": int(rot.shape[0]),
        "fileJoints": bvh.joint_count,
        "mapping": rep.get("mapping"),
        "virtual": rep.get("virtual", []),
        "collapsed": rep.get("collapsed", []),
        "ignored": rep.get("ignored", []),
        "lossy": rep.get("lossy", []),
        **check,
        "seconds": round(time.time() - t0, 2),
        "secondsCanonical": round(t_canon, 2),
    }


# ---------------------------------------------------------------------------------------------------------
# the command


#: The subfolder of the output that holds every ASF/AMC clip (training/data.py ``data.subfolders``).
ASFAMC_SUBFOLDER = "asfamc"


def default_files(data_dir: Path) -> list[tuple[Path, str]]:
    """(path, use) for the files of a data folder (SOURCES.json when present; its ASF skeletons, use
    ``skeleton``, are not files to prepare: each AMC clip takes the one .asf in its folder)."""
    src = data_dir / "SOURCES.json"
    if src.is_file():
        doc = json.loads(src.read_text())
        return [(Path(e["path"]) if e.get("path") else data_dir / e["file"], e.get("use", "train")) for e in doc.get("files", [])
                if e.get("use") != "skeleton"]
    return [(p, "train") for p in sorted(data_dir.glob("*.bvh"))]


def output_subfolder(path: Path, use: str) -> str:
    """Where under the output a prepared file goes: ``eval`` (evaluation clips), ``asfamc`` (AMC clips), else ``""``."""
    if use != "train":
        return "eval"
    return ASFAMC_SUBFOLDER if Path(path).suffix.lower() == ".amc" else ""


def asf_amc_jobs(paths: list[Path], asf: Path | None = None) -> list[tuple[Path, str, Path | None]]:
    """(path, use, skeleton) for the FILES of the command line: a ``.amc`` clip takes ``asf`` when given, else
    the one ``.asf`` in its folder; a folder is an ASF/AMC folder (its ``.amc`` files with its one ``.asf``) or a
    folder of such subject folders (e.g. the CMU layout ``01/01.asf``, ``01/01_01.amc``); anything else is a
    BVH file (skeleton None). Raises PrepareError for an AMC or a folder without exactly one ASF."""

    def one_asf(folder: Path, what: str) -> Path:
        found = sorted(folder.glob("*.asf")) + sorted(p for p in folder.glob("*.ASF") if p.suffix == ".ASF")
        if len(found) != 1:
            raise PrepareError(f"{what}: its folder {folder} has {len(found)} .asf files, not one (give the skeleton with --asf)")
        return found[0]

    jobs: list[tuple[Path, str, Path | None]] = []
    for p in paths:
        if p.is_dir():
            subjects = [p] if any(p.glob("*.amc")) else sorted(d for d in p.iterdir() if d.is_dir() and any(d.glob("*.amc")))
            if not subjects:
                raise PrepareError(f"{p}: a folder with no .amc clips (nor subject folders holding them)")
            for d in subjects:
                skel = asf if asf is not None else one_asf(d, str(d))
                jobs += [(a, "train", skel) for a in sorted(d.glob("*.amc"))]
        elif p.suffix.lower() == ".amc":
            jobs.append((p, "train", asf if asf is not None else one_asf(p.parent, str(p))))
        else:
            jobs.append((p, "train", None))
    return jobs


def _load_index(path: Path) -> dict:
    if path.is_file():
        try:
            doc = json.loads(path.read_text())
            if isinstance(doc.get("files"), dict):
                return doc
        except json.JSONDecodeError:
            pass
    return {"files": {}}


def main_prepare(argv: list[str] | None = None) -> int:
    """``python -m training prepare``; returns the exit status (0 when at least one file was prepared)."""
    ap = argparse.ArgumentParser(
        prog="python -m training prepare",
        description="BVH files -> canonical clips at the model fps (npz + index.json), checked against the file's own FK.",
    )
    ap.add_argument("files", nargs="*", type=Path,
                    help="BVH files, AMC clips (with --asf, else the one .asf next to each), or ASF/AMC folders such as a "
                         "folder of CMU subject folders (default: the files of --data, see SOURCES.json)")
    ap.add_argument("--asf", type=Path, default=None, help="the ASF skeleton of the .amc FILES")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="data folder (default: .cache/data)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: training/data/prepared)")
    ap.add_argument("--fps", type=float, default=30.0, help="model frame rate (default: 30)")
    ap.add_argument("--units", choices=sorted(UNIT_SCALES), default=None,
                    help="units of the files (default: detected by the canonicaliser)")
    ap.add_argument("--tolerance", type=float, default=TOLERANCE_CM, help="position check tolerance in cm (default: 1e-3)")
    ap.add_argument("--jobs", type=int, default=0, help="worker threads and processes (default: one per core)")
    args = ap.parse_args(argv)

    if args.files:
        try:
            jobs = asf_amc_jobs(args.files, args.asf)
        except PrepareError as e:
            print(f"prepare: {e}", file=sys.stderr)
            return 1
    else:
        if not args.data.is_dir():
            print(f"prepare: data folder {args.data} does not exist (run `python -m training fetch` first)", file=sys.stderr)
            return 1
        try:
            jobs = [(p, use, _only_asf_in(p.parent) if p.suffix.lower() == ".amc" else None)
                    for p, use in default_files(args.data)]
        except OSError as e:
            print(f"prepare: {e}", file=sys.stderr)
            return 1
        no_skel = [p for p, _, skel in jobs if p.suffix.lower() == ".amc" and skel is None]
        if no_skel:
            print(f"prepare: {no_skel[0]}: its folder has no single .asf skeleton (SOURCES.json: run `python -m training "
                  "fetch` with the mirror again)", file=sys.stderr)
            return 1
    if not jobs:
        print("prepare: no BVH files", file=sys.stderr)
        return 1
    try:
        canonical_command()
    except PrepareError as e:
        print(f"prepare: {e}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    index_path = args.out / "index.json"
    index = _load_index(index_path)
    index["fps"] = args.fps
    index["tolerance"] = args.tolerance
    index["$comment"] = "Written by `python -m training prepare`: one entry per BVH file (docs/ARCHITECTURE.md)."
    ok = 0
    n = len(jobs)
    t_all = time.time()
    workers = args.jobs or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="tdcn-prepare-") as canon_dir:
        # 1. every canonical clip file from one Node process on `workers` threads (the batch machinery);
        # 2. the boundary checks and resampling (numpy) on `workers` processes.
        print(f"prepare: {n} files, canonicalising on {workers} worker thread(s) ...", flush=True)
        try:
            pre = run_canonical_many([(p, skel) for p, _, skel in jobs if p.is_file()], Path(canon_dir), args.units, workers)
        except PrepareError as e:
            print(f"prepare: {e}", file=sys.stderr)
            return 1
        print(f"prepare: canonicalised {sum(r['ok'] for r in pre.values())}/{len(pre)} in one process "
              f"({time.time() - t_all:.1f} s); checking on {workers} process(es) ...", flush=True)
        tasks = []
        for k, (path, use, skel) in enumerate(jobs, start=1):
            sub = output_subfolder(path, use)
            out_dir = args.out / sub if sub else args.out
            tasks.append((k, path, out_dir, args.fps, args.units, args.tolerance, skel, pre.get(path)))
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork")) as pool:
            for k, entry, reason in pool.map(_prepare_job, tasks):
                path, use, _ = jobs[k - 1]
                sub = output_subfolder(path, use)
                stem = f"{sub}/{path.stem}" if sub == ASFAMC_SUBFOLDER else path.stem
                out_dir = args.out / sub if sub else args.out
                prefix = f"[{k}/{n}] {path.name}"
                if entry is not None:
                    entry["use"] = use
                    entry["file"] = f"{sub}/{entry['file']}" if sub else entry["file"]
                    index["files"][stem] = entry
                    ok += 1
                    approx = ""
                    if entry["approximateJoints"]:
                        approx = (f"; {len(entry['approximateJoints'])} joints below lossy/moving joints, "
                                  f"max {entry['maxApproximateErrorCm']:.3g} cm")
                    print(
                        f"{prefix}: ok, {entry['framesBefore']} frames @ {entry['fpsSource']:g} fps -> {entry['framesAfter']} @ "
                        f"{args.fps:g}, units {entry['units']}, virtual {entry['virtual'] or '-'}, "
                        f"max position error {entry['maxPositionErrorCm']:.2e} cm{approx} ({entry['seconds']:.1f} s)",
                        flush=True,
                    )
                else:
                    index["files"][stem] = {"source": path.name, "status": "failed", "use": use, "error": reason}
                    stale = out_dir / f"{path.stem}.npz"
                    if stale.exists():
                        stale.unlink()
                    print(f"{prefix}: FAILED: {reason}", file=sys.stderr, flush=True)
    tmp = index_path.with_suffix(".json.part")
    tmp.write_text(json.dumps(index, indent=2) + "\n")
    os.replace(tmp, index_path)
    print(f"prepare: {ok}/{n} files ok -> {args.out} (index.json) in {time.time() - t_all:.1f} s", flush=True)
    return 0 if ok > 0 else 1


if __name__ == "__main__":
    sys.exit(main_prepare())
