"""Shared pytest setup for the Python tests: quiet CPU threading, the repo on sys.path, synthetic data.

The machine's cores are shared: OMP_WAIT_POLICY=PASSIVE (set before torch is imported) and one torch thread.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import pytest  # noqa: E402
import torch  # noqa: E402

torch.set_num_threads(1)

# Source names as in the real data, so that the default split config applies to the synthetic clips.
SYNTHETIC_SOURCES = ("test.bvh", "test2.bvh", "01_01.bvh", "01_03.bvh", "test3.bvh")


@pytest.fixture(scope="session")
def synthetic_data_dir(tmp_path_factory) -> str:
    """A directory of synthetic prepared clips (``*.npz`` in the prepared-data format), 240 frames each."""
    from training.synthetic import write_synthetic_dataset

    d = tmp_path_factory.mktemp("prepared")
    write_synthetic_dataset(str(d), sources=SYNTHETIC_SOURCES, frames=240, seed=3)
    return str(d)


@pytest.fixture(autouse=True)
def _seed():
    torch.manual_seed(0)
    yield
