"""training/prepare.py and training/resample.py.

The real-file tests run the TypeScript `canonical` command (src/cli/main.ts) through node, as `prepare` does.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from training import metrics as M
from training.bvh import UNIT_SCALES, local_transforms, read_bvh
from training.geometry.fk import forward_kinematics_np
from training.prepare import PrepareError, canonical_skeleton, file_positions, main_prepare, prepare_file
from training.resample import resample_clip, resampled_frame_count, snap_fps

DATA = Path(__file__).resolve().parents[2] / ".cache" / "data"
FILES = ["test.bvh", "test2.bvh", "test3.bvh", "01_01.bvh", "01_03.bvh", "Boxing_Toes.bvh"]
EXPECTED_FRAMES = {  # frames before -> after resampling to 30 fps
    "test": (7184, 7184), "test2": (3945, 3945), "test3": (3089, 3861), "01_01": (2752, 688), "01_03": (4511, 1128),
    "Boxing_Toes": (3069, 921),
}


# ---------------------------------------------------------------------------------------------- real files


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    missing = [f for f in FILES if not (DATA / f).is_file()]
    if missing:
        pytest.skip(f"{missing} missing in {DATA}: run `python -m training fetch`")
    # only the registry clips: `fetch` also lists the mirror's files (../shared/data) where that folder exists
    data = tmp_path_factory.mktemp("data")
    doc = json.loads((DATA / "SOURCES.json").read_text())
    doc["files"] = [{**e, "path": str(DATA / e["file"])} for e in doc["files"] if e["file"] in FILES]
    (data / "SOURCES.json").write_text(json.dumps(doc))
    out = tmp_path_factory.mktemp("prepared")
    rc = main_prepare(["--data", str(data), "--out", str(out)])
    assert rc == 0
    return out, json.loads((out / "index.json").read_text())


def test_prepare_real_files_index(prepared):
    out, index = prepared
    assert index["fps"] == 30
    assert set(index["files"]) == set(EXPECTED_FRAMES)
    for stem, (before, after) in EXPECTED_FRAMES.items():
        e = index["files"][stem]
        assert e["status"] == "ok", e
        assert e["maxPositionErrorCm"] <= 1e-3, (stem, e["maxPositionErrorCm"], e["worstJoint"])
        assert e["filePositionsErrorCm"] <= 1e-3
        assert (e["framesBefore"], e["framesAfter"]) == (before, after)
        assert len(e["checkedJoints"]) >= 10
        for k in ("mapping", "virtual", "lossy", "units", "scale", "fpsSource"):
            assert k in e
    assert index["files"]["test3"]["units"] == "m" and index["files"]["01_01"]["units"] == "cmu"
    # the evaluation-only clip is kept out of the training folder
    assert index["files"]["Boxing_Toes"]["file"] == "eval/Boxing_Toes.npz"
    assert (out / "eval" / "Boxing_Toes.npz").is_file() and not (out / "Boxing_Toes.npz").exists()


def test_prepare_real_files_npz(prepared):
    out, _ = prepared
    canon = canonical_skeleton()
    for stem, (_, after) in EXPECTED_FRAMES.items():
        sub = "eval/" if stem == "Boxing_Toes" else ""
        with np.load(out / f"{sub}{stem}.npz") as z:
            assert z["rotations"].shape == (after, 22, 4) and z["rotations"].dtype == np.float32
            assert z["root"].shape == (after, 3) and z["root"].dtype == np.float32
            assert z["offsets"].shape == (22, 3) and np.all(z["offsets"][0] == 0)
            assert float(z["fps"]) == 30.0 and str(z["source"]) == f"{stem}.bvh"
            q = z["rotations"]
            assert np.all(q[..., 0] >= 0)
            np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-6)
    assert canon["joints"] == M.JOINTS


@pytest.mark.parametrize("stem,step", [("test", 1), ("01_03", 4)])
def test_prepare_keeps_world_positions(prepared, stem, step):
    """The stored clip (float32, resampled) reproduces the file's world joint positions to 1e-3 cm.

    At 30 fps (LAFAN1) every frame is a source frame; CMU 120 fps -> 30 fps keeps every 4th frame exactly.
    """
    out, index = prepared
    e = index["files"][stem]
    with np.load(out / f"{stem}.npz") as z:
        pos = forward_kinematics_np(M.PARENTS, z["offsets"], z["rotations"], z["root"])[0]
    b = read_bvh(DATA / f"{stem}.bvh", scale=e["scale"])
    file_pos = file_positions(b)[::step]
    assert file_pos.shape[0] == pos.shape[0]
    for cname in e["checkedJoints"]:
        c = M.JOINTS.index(cname)
        f = b.index(e["mapping"][cname])
        err = np.linalg.norm(pos[:, c] - file_pos[:, f], axis=-1).max()
        assert err <= 1e-3, (stem, cname, err)


def test_prepare_reports_failures_and_goes_on(tmp_path):
    good = tmp_path / "synthetic.bvh"
    good.write_text(synthetic_bvh(frames=13, fps=60))
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n")
    out = tmp_path / "out"
    assert main_prepare([str(bad), str(good), "--out", str(out)]) == 0
    index = json.loads((out / "index.json").read_text())
    assert index["files"]["broken"]["status"] == "failed" and index["files"]["broken"]["error"]
    e = index["files"]["synthetic"]
    assert e["status"] == "ok" and e["maxPositionErrorCm"] <= 1e-3
    assert (e["framesBefore"], e["framesAfter"]) == (13, 7)
    assert main_prepare([str(bad), "--out", str(tmp_path / "out2")]) == 1  # nothing worked -> non-zero


# ---------------------------------------------------------------------------------------- without node


def synthetic_bvh(frames: int = 11, fps: float = 60.0, seed: int = 0) -> str:
    """A BVH file with the canonical joint names and hierarchy (ZXY Euler channels, T-pose offsets)."""
    canon = canonical_skeleton()
    rng = np.random.default_rng(seed)
    names, parents = canon["joints"], canon["parents"]
    lengths = [0, 10, 11, 12, 15, 11, 9, 44, 42, 15, 9, 44, 42, 15, 13, 12, 28, 25, 13, 12, 28, 25]
    lines = ["HIERARCHY"]

    def emit(j, depth):
        ind = "  " * depth
        kw = "ROOT" if j == 0 else "JOINT"
        lines.append(f"{ind}{kw} {names[j]}")
        lines.append(ind + "{")
        d = canon["boneDirections"][j] or [0, 0, 0]
        off = [0.0, 95.0, 0.0] if j == 0 else [round(x * lengths[j], 4) for x in d]
        lines.append(f"{ind}  OFFSET {off[0]} {off[1]} {off[2]}")
        ch = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" if j == 0 else "CHANNELS 3 Zrotation Xrotation Yrotation"
        lines.append(f"{ind}  {ch}")
        kids = [c for c in range(len(names)) if parents[c] == j]
        for c in kids:
            emit(c, depth + 1)
        if not kids:
            lines.extend([f"{ind}  End Site", ind + "  {", f"{ind}    OFFSET 0 5 0", ind + "  }"])
        lines.append(ind + "}")

    emit(0, 0)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {1.0 / fps:.8f}"]
    order = []

    def walk(j):
        order.append(j)
        for c in [c for c in range(len(names)) if parents[c] == j]:
            walk(c)

    walk(0)
    t = np.arange(frames) / fps
    for f in range(frames):
        vals = [10 * t[f], 95 + np.sin(t[f]), 30 * t[f]]
        for j in order:
            vals += list(20 * np.sin(2 * np.pi * (0.5 + 0.1 * j) * t[f] + rng.uniform(0, 1, 3)))
        lines.append(" ".join(f"{v:.6f}" for v in vals))
    return "\n".join(lines) + "\n"


def _fake_canonical(corrupt: bool = False):
    """A stand-in for the TypeScript command on a rig that already is canonical (names, hierarchy, T-pose)."""

    def run(path, out_json, units):
        b = read_bvh(path)
        canon = canonical_skeleton()
        idx = [b.index(n) for n in canon["joints"]]
        rots, trans = local_transforms(b)
        pos = file_positions(b)
        rot = rots[:, idx]
        if corrupt:
            rot[:, 7] = [1, 0, 0, 0]
        off = b.offsets[idx].copy()
        off[0] = 0
        return {
            "file": str(path), "fps": b.fps, "frames": b.frame_count, "units": "cm", "scale": 1.0,
            "report": {"mapping": {n: n for n in canon["joints"]}, "virtual": [], "collapsed": [], "ignored": [], "lossy": []},
            "joints": canon["joints"], "parents": canon["parents"], "offsets": off.ravel().tolist(),
            "rotations": rot.ravel().tolist(), "root": trans[:, 0].ravel().tolist(),
            "filePositions": pos[:, idx].ravel().tolist(),
        }

    return run


def test_prepare_file_with_a_stand_in(tmp_path):
    p = tmp_path / "canon.bvh"
    p.write_text(synthetic_bvh(frames=11, fps=60))
    e = prepare_file(p, tmp_path / "out", fps=30, canonical_fn=_fake_canonical())
    assert e["status"] == "ok" and e["framesAfter"] == 6 and e["maxPositionErrorCm"] < 1e-6
    with np.load(tmp_path / "out" / "canon.npz") as z:
        rot, root = z["rotations"], z["root"]
    b = read_bvh(p)
    file_pos = file_positions(b)[::2]  # 60 -> 30 fps: every other frame exactly
    idx = [b.index(n) for n in M.JOINTS]
    off = b.offsets[idx].copy()
    off[0] = 0
    np.testing.assert_allclose(forward_kinematics_np(M.PARENTS, off, rot, root)[0], file_pos[:, idx], atol=1e-3)
    with pytest.raises(PrepareError, match="does not reproduce"):
        prepare_file(p, tmp_path / "out", fps=30, canonical_fn=_fake_canonical(corrupt=True))


def test_resample():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(9, 22, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    r = rng.normal(size=(9, 3))
    # same rate: unchanged; 120 -> 30: every 4th frame exactly; 24 -> 30: floor(8 * 30 / 24) + 1 = 11 frames
    q1, r1 = resample_clip(q, r, 30, 30)
    np.testing.assert_array_equal(q1, q)
    q4, r4 = resample_clip(q, r, 120, 30)
    np.testing.assert_array_equal(q4, q[::4])
    np.testing.assert_array_equal(r4, r[::4])
    q5, r5 = resample_clip(q, r, 24, 30)
    assert q5.shape == (11, 22, 4) and resampled_frame_count(9, 24, 30) == 11
    # sample 1 is at source frame 0.8: the root is linear, rotations on the shortest arc
    np.testing.assert_allclose(r5[1], 0.2 * r[0] + 0.8 * r[1])
    np.testing.assert_allclose(np.linalg.norm(q5, axis=-1), 1.0)
    np.testing.assert_allclose(r5[-1], r[8])
    assert resampled_frame_count(2752, 120, 30) == 688 and resampled_frame_count(1, 24, 30) == 1
    assert snap_fps(1 / 0.033333) == 30.0 and snap_fps(1 / 0.0083333) == 120.0 and snap_fps(29.5) == 29.5
    assert UNIT_SCALES["m"] == 100.0
