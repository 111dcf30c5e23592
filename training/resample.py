"""Frame-rate conversion of canonical clips: slerp for rotations, linear for the root.

Sample k (k = 0 .. floor((F - 1) * fps / fps_src)) is taken at time k / fps, i.e. at source frame
u = k * fps_src / fps; between source frames i = floor(u) and i + 1 rotations are slerped (shortest path,
as src/math/quat.ts `qslerpAt`) and the root is interpolated linearly. The first sample is the first source
frame; the last sample is at or before the last source frame.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry.quaternion import qslerp_np

__all__ = ["snap_fps", "resampled_frame_count", "resample_clip"]


def snap_fps(fps: float, tol: float = 1e-3) -> float:
    """1 / 0.033333 = 30.0003: snap a frame rate within `tol` (relative) of an integer to that integer."""
    r = round(fps)
    if r > 0 and abs(fps - r) <= tol * r:
        return float(r)
    return float(fps)


def resampled_frame_count(frames: int, fps_src: float, fps: float) -> int:
    """floor((F - 1) * fps / fps_src) + 1 (with the 1e-6 tolerance of src/retarget/resample.ts)."""
    if frames <= 1:
        return max(0, int(frames))
    return int(math.floor((frames - 1) * fps / fps_src + 1e-6)) + 1


def resample_clip(rotations: np.ndarray, root: np.ndarray, fps_src: float, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """rotations ``(F, J, 4)``, root ``(F, 3)`` cm at ``fps_src`` -> (rotations ``(K, J, 4)``, root ``(K, 3)`` cm)
    at ``fps``, float64, K = ``resampled_frame_count(F, fps_src, fps)``."""
    rotations = np.asarray(rotations, dtype=np.float64)
    root = np.asarray(root, dtype=np.float64)
    F = rotations.shape[0]
    if fps_src <= 0 or fps <= 0:
        raise ValueError("frame rates must be positive")
    if F == 0:
        return rotations.copy(), root.copy()
    if fps_src == fps:
        return rotations.copy(), root.copy()
    K = resampled_frame_count(F, fps_src, fps)
    # as src/retarget/resample.ts: u = k * fps_src / fps, snapped to an integer within 1e-9
    u = np.arange(K, dtype=np.float64) * fps_src / fps
    ru = np.round(u)
    u = np.where(np.abs(u - ru) < 1e-9, ru, u)
    i0 = np.floor(u).astype(np.int64)
    t = u - i0
    last = i0 >= F - 1
    i0 = np.where(last, F - 1, i0)
    t = np.where(last, 0.0, t)
    i1 = np.where(t > 0, i0 + 1, i0)
    rot = qslerp_np(rotations[i0], rotations[i1], t[:, None])
    # exact source frames stay exact (no renormalisation noise)
    exact = t == 0
    rot[exact] = rotations[i0[exact]]
    rt = (1.0 - t[:, None]) * root[i0] + t[:, None] * root[i1]
    rt[exact] = root[i0[exact]]
    return rot, rt

