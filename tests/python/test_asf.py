"""training/asf.py (the boundary check's ASF/AMC reader) and `prepare` on ASF/AMC pairs: small pairs written
here with known answers, malformed files, a written humanoid pair through the real `canonical` command, and the
CMU files where they are present (../shared/data/cmu-asfamc, never copied into the repository)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from training.asf import AsfError, read_asf_amc
from training.prepare import PrepareError, asf_amc_jobs, main_prepare, prepare_file

ROOT = Path(__file__).resolve().parents[2]
IN = 2.54


def asf_text(bones, hierarchy, length=1.0, angle="deg", root=None):
    """An ASF (CRLF line ends, as CMU's): bones are (name, direction, length, axis, dof)."""
    lines = [":version 1.10", ":name test", ":units", "  mass 1.0", f"  length {length}", f"  angle {angle}", ":root"]
    lines += root or ["  order TX TY TZ RX RY RZ", "  axis XYZ", "  position 0 0 0", "  orientation 0 0 0"]
    lines.append(":bonedata")
    for i, (name, d, ln, axis, dof) in enumerate(bones, start=1):
        lines += ["  begin", f"    id {i}", f"    name {name}", f"    direction {d}", f"    length {ln}", f"    axis {axis}"]
        if dof:
            lines.append(f"    dof {dof}")
        lines.append("  end")
    lines += [":hierarchy", "  begin", *[f"    {h}" for h in hierarchy], "  end"]
    return "\r\n".join(lines) + "\r\n"


def amc_text(frames, header=(":FULLY-SPECIFIED", ":DEGREES")):
    lines = ["#!OML:ASF test.asf", *header]
    for i, f in enumerate(frames, start=1):
        lines += [str(i), *f]
    return "\r\n".join(lines) + "\r\n"


def write_pair(tmp_path, asf, amc, stem="clip"):
    (tmp_path / "skel.asf").write_text(asf, newline="")
    (tmp_path / f"{stem}.amc").write_text(amc, newline="")
    return tmp_path / "skel.asf", tmp_path / f"{stem}.amc"


def chain(tmp_path, axis="0 0 0 XYZ", dof="rz", direction="0 1 0", values="90", length=1.0):
    bones = [("a", direction, 10, axis, dof), ("b", "1 0 0", 5, "0 0 0 XYZ", "")]
    asf, amc = write_pair(tmp_path, asf_text(bones, ["root a", "a b"], length=length), amc_text([["root 0 0 0 0 0 0", f"a {values}"]]))
    return read_asf_amc(asf, amc)


def test_two_bone_chain_turned_90_degrees(tmp_path):
    r = chain(tmp_path)
    assert r.names == ["root", "a", "b"] and r.parents == [-1, 0, 1] and r.frame_count == 1
    np.testing.assert_allclose(r.positions[0], [[0, 0, 0], [0, 0, 0], [-10 * IN, 0, 0]], atol=1e-9)


def test_axis_frame_and_dof_order(tmp_path):
    # C = Rz(90): rx turns about world y, (10, 0, 0) -> (0, 0, -10)
    np.testing.assert_allclose(chain(tmp_path, axis="0 0 90 XYZ", dof="rx", direction="1 0 0").positions[0, 2], [0, 0, -10 * IN], atol=1e-9)
    # dof rx rz: x first (Rz Rx); rz rx: z first
    np.testing.assert_allclose(chain(tmp_path, dof="rx rz", values="90 90").positions[0, 2], [0, 0, 10 * IN], atol=1e-9)
    np.testing.assert_allclose(chain(tmp_path, dof="rz rx", values="90 90").positions[0, 2], [-10 * IN, 0, 0], atol=1e-9)
    # the axis angles are about x, y, z whatever the order: 90 0 0 ZYX is Rx(90)
    np.testing.assert_allclose(chain(tmp_path, axis="90 0 0 ZYX", dof="rz", direction="1 0 0").positions[0, 2], [0, 0, 10 * IN], atol=1e-9)


def test_units_and_root(tmp_path):
    r = chain(tmp_path, length=0.45, values="0")
    assert r.scale == pytest.approx(2.54 / 0.45)
    np.testing.assert_allclose(r.positions[0, 2], [0, 10 * 2.54 / 0.45, 0], atol=1e-9)
    bones = [("a", "0 1 0", 10, "0 0 0 XYZ", "")]
    root = ["order RZ TY TX TZ", "axis XYZ", "position 7 8 9", "orientation 0 0 0"]
    asf, amc = write_pair(tmp_path, asf_text(bones, ["root a"], root=root), amc_text([["root 90 2 1 3"]]))
    r = read_asf_amc(asf, amc, scale=1.0)
    np.testing.assert_allclose(r.positions[0, 0], [1, 2, 3])


@pytest.mark.parametrize("frames, match", [
    ([["root 0 0 0 0 0 0", "a 1"], ["root 0 0 0 0 0 0"]], "lacks bone 'a'"),
    ([["root 0 0 0 0 0 0", "a 1", "tail 2"]], "unknown bone 'tail'"),
    ([["root 0 0 0 0 0 0", "a 1 2"]], "bone 'a' has 1 dofs, the line gives 2 values"),
    ([["root 0 0 0 0 0 0", "a nan"]], "is not a finite number"),
    ([], "no frames"),
])
def test_malformed_amc(tmp_path, frames, match):
    asf, amc = write_pair(tmp_path, asf_text([("a", "0 1 0", 10, "0 0 0 XYZ", "rx")], ["root a"]), amc_text(frames))
    with pytest.raises(AsfError, match=match):
        read_asf_amc(asf, amc)


def test_pair_the_wrong_way_round(tmp_path):
    asf, amc = write_pair(tmp_path, asf_text([("a", "0 1 0", 10, "0 0 0 XYZ", "rx")], ["root a"]), amc_text([["root 0 0 0 0 0 0", "a 1"]]))
    with pytest.raises(AsfError, match="AMC motion, not an ASF"):
        read_asf_amc(amc, amc)
    with pytest.raises(AsfError, match="ASF skeleton, not an AMC"):
        read_asf_amc(asf, asf)


def humanoid_pair(folder: Path, stem="walk", frames=12):
    """A CMU-named humanoid ASF (0.45 length units) and an AMC of ``frames`` frames of moving dofs."""
    bones, hier = [], []
    for s, x in (("l", 0.5), ("r", -0.5)):
        bones += [(f"{s}hipjoint", f"{x} -1 0", 1.5, "0 0 0 XYZ", ""), (f"{s}femur", "0 -1 0", 7, f"0 0 {40 * x} XYZ", "rx ry rz"),
                  (f"{s}tibia", "0 -1 0", 7, f"0 0 {40 * x} XYZ", "rx"), (f"{s}foot", "0 -0.3 1", 2, "-90 0 0 XYZ", "rx rz"),
                  (f"{s}toes", "0 0 1", 1, "-90 0 0 XYZ", "rx")]
        hier += [f"{s}hipjoint {s}femur", f"{s}femur {s}tibia", f"{s}tibia {s}foot", f"{s}foot {s}toes"]
    bones += [(n, "0 1 0", ln, "0 0 0 XYZ", "rx ry rz") for n, ln in
              (("lowerback", 2), ("upperback", 2), ("thorax", 2), ("lowerneck", 1.7), ("upperneck", 1.7), ("head", 1.7))]
    for s, x in (("l", 1), ("r", -1)):
        bones += [(f"{s}clavicle", f"{x} 0.3 0", 3, "0 0 0 XYZ", "ry rz"), (f"{s}humerus", f"{x} 0 0", 5, f"180 {-30 * x} {-90 * x} XYZ", "rx ry rz"),
                  (f"{s}radius", f"{x} 0 0", 3.5, f"180 {-30 * x} {-90 * x} XYZ", "rx"), (f"{s}wrist", f"{x} 0 0", 1.5, "0 90 90 XYZ", "ry"),
                  (f"{s}hand", f"{x} 0 0", 0.7, "0 90 90 XYZ", "rx rz")]
        hier += [f"{s}clavicle {s}humerus", f"{s}humerus {s}radius", f"{s}radius {s}wrist", f"{s}wrist {s}hand"]
    hier = ["root lhipjoint rhipjoint lowerback", *hier[:8], "lowerback upperback", "upperback thorax",
            "thorax lowerneck lclavicle rclavicle", "lowerneck upperneck", "upperneck head", *hier[8:]]
    rng = np.random.default_rng(3)
    rows = []
    for f in range(frames):
        row = [f"root {0.1 * f} 17 {0.2 * f} {3 * np.sin(f / 3):.4f} {10 * f} 2"]
        for name, _, _, _, dof in bones:
            if dof:
                row.append(f"{name} " + " ".join(f"{v:.4f}" for v in rng.uniform(-25, 25, len(dof.split()))))
        rows.append(row)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "subject.asf").write_text(asf_text(bones, hier, length=0.45), newline="")
    (folder / f"{stem}.amc").write_text(amc_text(rows), newline="")
    return folder / "subject.asf", folder / f"{stem}.amc"


def test_jobs_from_folders_and_files(tmp_path):
    a1, c1 = humanoid_pair(tmp_path / "data" / "01", "01_01")
    _, c2 = humanoid_pair(tmp_path / "data" / "02", "02_01")
    jobs = asf_amc_jobs([tmp_path / "data"])
    assert [(j[0].name, j[2].parent.name) for j in jobs] == [("01_01.amc", "01"), ("02_01.amc", "02")]
    assert asf_amc_jobs([c1]) == [(c1, "train", a1)]
    assert asf_amc_jobs([c2], asf=a1) == [(c2, "train", a1)]
    (tmp_path / "data" / "01" / "other.asf").write_text("")
    with pytest.raises(PrepareError, match="2 .asf files, not one"):
        asf_amc_jobs([c1])


needs_node = pytest.mark.skipif(
    shutil.which("node") is None or not (ROOT / "node_modules" / "tsx" / "dist" / "cli.mjs").is_file(),
    reason="node and node_modules (tsx) are needed to run the canonical command",
)


@needs_node
def test_prepare_a_written_pair(tmp_path):
    asf, amc = humanoid_pair(tmp_path / "subject")
    e = prepare_file(amc, tmp_path / "out", fps=30, asf=asf)
    assert e["status"] == "ok" and e["units"] == "cmu" and e["virtual"] == []
    assert e["maxPositionErrorCm"] < 1e-3 and e["filePositionsErrorCm"] < 1e-3
    assert e["framesBefore"] == 12 and e["fpsSource"] == 120 and e["framesAfter"] == 3
    assert e["mapping"]["LeftHand"] == "lwrist" and e["skeleton"] == str(asf)
    with np.load(tmp_path / "out" / "walk.npz") as z:
        assert z["rotations"].shape == (3, 22, 4)
    # the command on the folder, through its index: AMC clips go to asfamc/ (CMU's names are also its BVH names)
    assert main_prepare([str(tmp_path / "subject"), "--out", str(tmp_path / "out2")]) == 0
    index = json.loads((tmp_path / "out2" / "index.json").read_text())
    assert index["files"]["asfamc/walk"]["status"] == "ok" and index["files"]["asfamc/walk"]["file"] == "asfamc/walk.npz"
    assert (tmp_path / "out2" / "asfamc" / "walk.npz").is_file() and not (tmp_path / "out2" / "walk.npz").exists()


@needs_node
def test_prepare_without_files_takes_the_amc_clips_of_sources_json(tmp_path):
    """`prepare` with no FILES reads SOURCES.json (fetch's, with the mirror's cmu-asfamc entries): an AMC clip
    is prepared with the one .asf of its folder; the .asf entry itself (use "skeleton") is not a job."""
    asf, amc = humanoid_pair(tmp_path / "mirror" / "cmu-asfamc" / "01")
    data = tmp_path / "data"
    data.mkdir()
    (data / "SOURCES.json").write_text(json.dumps({"files": [
        {"file": asf.name, "path": str(asf), "use": "skeleton"}, {"file": amc.name, "path": str(amc), "use": "train"}]}))
    assert main_prepare(["--data", str(data), "--out", str(tmp_path / "out")]) == 0
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert list(index["files"]) == ["asfamc/walk"] and index["files"]["asfamc/walk"]["skeleton"] == str(asf)


def _cmu_dir():
    for d in (ROOT.parent / "shared" / "data" / "cmu-asfamc", ROOT.parent.parent / "shared" / "data" / "cmu-asfamc"):
        if d.is_dir():
            return d
    return None


def test_cmu_01_01_against_its_bvh():
    d = _cmu_dir()
    bvh_path = ROOT / ".cache" / "data" / "01_01.bvh"
    if d is None or not bvh_path.is_file():
        print("note: ../shared/data/cmu-asfamc or .cache/data/01_01.bvh is absent: the CMU comparison does not run")
        return
    from training.bvh import read_bvh
    from training.prepare import file_positions

    a = read_asf_amc(d / "01" / "01.asf", d / "01" / "01_01.amc")
    b = read_bvh(bvh_path, scale=2.54 / 0.45)
    pb = file_positions(b)[1:]  # the BVH conversion puts a pose of its own first (BVH frame f + 1 = AMC frame f)
    assert a.frame_count == b.frame_count - 1 == 2751
    err = np.linalg.norm(a.positions - pb, axis=-1).max(axis=0)
    below_thorax = [a.index(n) for n in ("root", "lfemur", "ltibia", "lfoot", "ltoes", "rtoes", "lowerback", "upperback", "thorax")]
    assert err[below_thorax].max() < 0.1  # the upper body differs by the thorax length the BVH drops (11.66 cm)
    assert err[a.index("head")] == pytest.approx(2.06488 * 2.54 / 0.45, abs=0.01)
