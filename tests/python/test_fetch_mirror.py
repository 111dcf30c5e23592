"""`fetch --mirror`: the Bandai Namco / CMU 131 / CMU ASF/AMC sources are checked in place (never copied), downloaded from
their public source when missing, and a wrong sha256 names the file."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from training import fetch as Fe
from training.prepare import default_files

REPO = Path(__file__).resolve().parents[2]


def _entry(rel: str, data: bytes, url: str) -> dict:
    e = {"file": Path(rel).name, "rel": rel, "sha256": hashlib.sha256(data).hexdigest(), "dataset": "d",
         "licence": "l", "origin": "mirror", "member": rel, "use": "train", "source": "s", "url": url}
    return e


def test_manifest_knows_every_mirror_folder():
    entries = Fe.mirror_files()
    assert len(entries) == 174 + 336 + 3 + 28 + 3  # Bandai 1 and 2, CMU 131, CMU 01-03 ASF/AMC (28 clips, 3 skeletons)
    assert sum(e["use"] == "skeleton" for e in entries) == 3 and all(
        (e["use"] == "skeleton") == e["file"].endswith(".asf") for e in entries)
    amc = next(x for x in entries if x["rel"] == "cmu-asfamc/02/02_05.amc")
    assert amc["url"] == ("https://raw.githubusercontent.com/cyun9601/CMU-MOCAP-Data/"
                          "2bedcd3b002488f7053d2b8c42690beddbf6620a/data/CMU/asfamc/subjects/02/02_05.amc")
    assert {e["dataset"] for e in entries} == {m["dataset"] for m in Fe.MIRROR_SOURCES}
    e = next(x for x in entries if x["file"] == "131_01.bvh")
    assert e["url"] == ("https://raw.githubusercontent.com/yuki-koyama/bvh11/"
                        "c9072174fe89e0bf9776a092179b464ea39975e5/resources/131_01.bvh")
    shared = REPO.parent / "shared" / "data" / "SHA256SUMS"
    if shared.is_file():  # the manifest is that folder's SHA256SUMS
        sums = {ln.split()[1][2:]: ln.split()[0] for ln in shared.read_text().splitlines() if ln.strip()}
        assert all(sums[x["rel"]] == x["sha256"] for x in entries)


def test_mirror_in_place_download_and_mismatch(tmp_path):
    mirror, data, remote = tmp_path / "mirror", tmp_path / "data", tmp_path / "remote"
    (mirror / "cmu").mkdir(parents=True)
    remote.mkdir()
    (mirror / "cmu" / "a.bvh").write_bytes(b"AAA")
    (remote / "b.bvh").write_bytes(b"BBB")
    (mirror / "cmu" / "c.bvh").write_bytes(b"not C")
    entries = [
        _entry("cmu/a.bvh", b"AAA", "file:///nonexistent/a.bvh"),
        _entry("cmu/b.bvh", b"BBB", (remote / "b.bvh").as_uri()),
        _entry("cmu/c.bvh", b"CCC", "file:///nonexistent/c.bvh"),
    ]
    with pytest.raises(Fe.FetchError, match="cmu/c.bvh"):
        Fe.fetch(data, files=[], quiet=True, mirror=mirror, mirror_entries=entries)
    doc = json.loads((data / "SOURCES.json").read_text())
    paths = {f["file"]: f["path"] for f in doc["files"]}
    assert paths["a.bvh"] == str((mirror / "cmu" / "a.bvh").resolve())  # read in place
    assert paths["b.bvh"] == str((data / "mirror" / "cmu" / "b.bvh").resolve())  # downloaded, checked
    assert "c.bvh" not in paths and not (data / "a.bvh").exists()
    files = dict((p.name, p) for p, _ in default_files(data))
    assert files["a.bvh"] == mirror / "cmu" / "a.bvh" or files["a.bvh"].resolve() == (mirror / "cmu" / "a.bvh").resolve()


def test_evalset_links_only_held_out_files(tmp_path):
    from training.evalset import held_out_files, main_evalset

    data = tmp_path / "data"
    data.mkdir()
    names = ["01_01.bvh", "01_03.bvh", "131_03.bvh", "dataset-1_dash_a_001.bvh", "dataset-1_dash_b_001.bvh",
             "dataset-1_walk_a_001.bvh", "Boxing_Toes.bvh"]
    for n in names:
        (data / n).write_text("HIERARCHY\n")
    doc = {"files": [{"file": n, "sha256": "0", "use": "eval-unseen" if n.startswith("Boxing") else "train"} for n in names]}
    (data / "SOURCES.json").write_text(json.dumps(doc))
    cfg = {"data": {"split": {"val_whole": ["01_03.bvh", "131_03.bvh", "dataset-1_dash_*"], "unseen_skeleton": []}}}
    got = [f[0] for f in held_out_files(cfg, data)]
    assert got == ["01_03.bvh", "131_03.bvh", "dataset-1_dash_a_001.bvh", "dataset-1_dash_b_001.bvh", "Boxing_Toes.bvh"]
    got = [f[0] for f in held_out_files(cfg, data, per_pattern=1, skip=["boxing*"])]
    assert got == ["01_03.bvh", "131_03.bvh", "dataset-1_dash_a_001.bvh"]
    cfg_path = tmp_path / "c.json"
    cfg_path.write_text(json.dumps(cfg))
    out = tmp_path / "set"
    assert main_evalset(["--config", str(cfg_path), "--data", str(data), "--out", str(out), "--per-pattern", "1"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.is_symlink()) == sorted(
        ["01_03.bvh", "131_03.bvh", "dataset-1_dash_a_001.bvh", "Boxing_Toes.bvh"])
    assert all((out / n).resolve() == (data / n).resolve() for n in ["01_03.bvh"])


def test_evalset_links_an_amc_clip_with_its_skeleton(tmp_path):
    """A held-out AMC clip is linked into <out>/<subject>/ beside the one .asf of its folder."""
    from training.evalset import main_evalset

    data = tmp_path / "data"
    (tmp_path / "m" / "02").mkdir(parents=True)
    data.mkdir()
    files = []
    for n in ("02.asf", "02_01.amc", "02_02.amc"):
        (tmp_path / "m" / "02" / n).write_text("x\n")
        files.append({"file": n, "path": str(tmp_path / "m" / "02" / n), "sha256": "0",
                      "use": "skeleton" if n.endswith(".asf") else "train"})
    (data / "SOURCES.json").write_text(json.dumps({"files": files}))
    cfg_path = tmp_path / "c.json"
    cfg_path.write_text(json.dumps({"data": {"split": {"val_whole": ["02_02.amc"], "unseen_skeleton": []}}}))
    out = tmp_path / "set"
    for _ in range(2):  # a second run replaces the links
        assert main_evalset(["--config", str(cfg_path), "--data", str(data), "--out", str(out)]) == 0
    assert sorted(p.name for p in (out / "02").iterdir()) == ["02.asf", "02_02.amc"]
    assert (out / "02" / "02.asf").resolve() == (tmp_path / "m" / "02" / "02.asf").resolve()
