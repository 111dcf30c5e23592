"""Every BVH the library writes reads the same in bvhio (issue 9, section 2; docs/ARCHITECTURE.md "Writing BVH").

bvhio (PyPI, pinned in training/requirements.txt) lets position channels replace the OFFSET, as Blender and
bvhTools do. For every preset and every rig the tests know as the target, with both methods (copy and the
shipped network), tests/helpers/write-reader-cases.ts writes the file and the library's own FK of the output;
bvhio's world positions must equal it on every file joint to 0.01 cm, with no fitted offset.
tests/bvh-readers.test.ts does the same with three.js' BVHLoader (which adds them).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import bvhio
import numpy as np
import pytest

from training.prepare import canonical_command

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def cases(tmp_path_factory) -> list[Path]:
    out = tmp_path_factory.mktemp("reader-cases")
    node, tsx = canonical_command()[:2]
    r = subprocess.run([node, tsx, str(REPO / "tests" / "helpers" / "write-reader-cases.ts"), str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    found = sorted(out.glob("*.json"), key=lambda p: int(p.stem))
    assert len(found) >= 2 * (8 + 7), "every preset and every rig family, both methods"
    return found


def test_bvhio_reads_every_written_file_as_the_library_computed_it(cases):
    bad = []
    methods = set()
    for case in cases:
        doc = json.loads(case.read_text())
        methods.add(doc["method"])
        want = np.asarray(doc["positions"], np.float64).reshape(doc["frames"], doc["joints"], 3)
        root = bvhio.readAsHierarchy(str(case.with_suffix(".bvh")))
        layout = root.layout()  # joints depth first, the order the file lists them
        assert len(layout) == doc["joints"], doc["name"]
        got = np.zeros_like(want)
        for f in range(doc["frames"]):
            root.loadPose(f)
            for i, (joint, _, _) in enumerate(layout):
                got[f, i] = np.asarray(joint.PositionWorld, np.float64) * doc["scale"]
        err = float(np.abs(got - want).max())
        if not err < 0.01:
            bad.append(f"{doc['name']} ({doc['method']}): {err:.4g} cm")
    assert methods == {"copy", "tdcn"}
    assert not bad, "\n".join(bad)
