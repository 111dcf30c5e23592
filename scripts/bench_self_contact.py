"""Cost of the self-contact losses (training/losses.py ``self_contact_losses``) at the training batch shape.

One thread, batch 16 x 81 frames of real prepared windows (training/data/prepared, mirror_prob 0.5): the median
time of the two terms forward and backward (as in a training step with a weight > 0) and forward only under
no_grad (as logged when both weights are 0).
Usage: OMP_WAIT_POLICY=PASSIVE .venv/bin/python scripts/bench_self_contact.py [REPEATS]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from training.contract import PARENTS  # noqa: E402
from training.data import MotionDataset  # noqa: E402
from training.geometry.fk import forward_kinematics  # noqa: E402
from training.losses import self_contact_losses  # noqa: E402


def main() -> int:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 12
    torch.set_num_threads(1)
    ds = MotionDataset("training/data/prepared", {"mirror_prob": 0.5}, 40, 40)
    b = ds.sample_batch(16, np.random.default_rng(0))
    rot, root = b["rotations"][:, 40:121], b["root"][:, 40:121]
    pos_a, _ = forward_kinematics(PARENTS, b["offsets_a"], rot, root)
    pos_b, _ = forward_kinematics(PARENTS, b["offsets_b"], rot, root)
    pos_b.requires_grad_(True)
    for mode in ("forward+backward", "forward, no_grad"):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            if mode == "forward+backward":
                out = self_contact_losses(pos_a, b["offsets_a"], pos_b, b["offsets_b"])
                (out["self_penetration"] + out["hand_contact"]).backward()
            else:
                with torch.no_grad():
                    self_contact_losses(pos_a, b["offsets_a"], pos_b, b["offsets_b"])
            times.append(time.perf_counter() - t)
        print(f"{mode}: median {1000 * float(np.median(times[2:])):.1f} ms over {repeats - 2} runs (batch 16 x 81 frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
