"""A small ASF/AMC reader in numpy, for `prepare`'s boundary check of ASF/AMC sources.

Written apart from the TypeScript reader (src/asf/) on purpose, with rotation matrices instead of
quaternions, so that the check compares two readings of the file. The rules (the Acclaim format as CMU uses it):

* ASF ``:units length L``: one file unit is 1/L inch (CMU: 0.45), so cm = value * 2.54 / L; ``angle deg|rad``
  for the ASF's angles; the AMC's ``:DEGREES``/``:RADIANS`` for its values (else the ASF's unit);
* bone b: ``direction`` (unit, world frame of the rest pose), ``length``, ``axis ax ay az ORDER`` (the local
  frame C_b: angles about x, y, z applied in ORDER, ``XYZ`` = x first about the fixed axes, C = Rz Ry Rx),
  ``dof`` (the AMC values, applied in that order: ``rx ry rz`` -> M = Rz Ry Rx);
* world rotation W_b = W_parent C_b M_b C_b^T (W_root = C_root M_root C_root^T, C_root from ``orientation``),
  a bone starts where its parent ends (the root's children at the root) and ends at
  start + W_b (direction * length);
* the joint of bone b is the bone's start; the root's world position is the AMC's tx ty tz (components its
  ``order`` lacks: the ASF ``position``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["AsfError", "AsfAmc", "read_asf_amc", "parse_asf", "parse_amc", "asf_scale"]


class AsfError(ValueError):
    """A malformed ASF or AMC file; the message names the file and, where there is one, the 1-based line."""

    def __init__(self, file_name: str, line: int, message: str):
        super().__init__(f"{file_name}:{line}: {message}" if line else f"{file_name}: {message}")
        self.file_name, self.line = file_name, line


@dataclass
class Bone:
    name: str
    direction: np.ndarray  # (3,) unit, world
    length: float  # file units
    axis: np.ndarray  # (3,) radians about x, y, z
    axis_order: str
    dof: list[str]
    line: int


@dataclass
class Asf:
    file_name: str
    length_unit: float = 1.0
    angle: str = "deg"
    root_order: list[str] = field(default_factory=list)
    root_axis: str = "XYZ"
    root_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    root_orientation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    bones: dict[str, Bone] = field(default_factory=dict)
    children: dict[str, list[str]] = field(default_factory=dict)


def _lines(text: str):
    for n, raw in enumerate(re.split(r"\r\n|\r|\n", text), start=1):
        t = raw.split("#", 1)[0].replace(",", " ").strip()
        if t:
            yield n, t.split()


def _num(file_name: str, n: int, w: str, what: str) -> float:
    try:
        x = float(w)
    except ValueError:
        raise AsfError(file_name, n, f"{what}: '{w}' is not a number") from None
    if not np.isfinite(x):
        raise AsfError(file_name, n, f"{what}: '{w}' is not a finite number")
    return x


def parse_asf(text: str, file_name: str = "<asf>") -> Asf:
    """Parse an ASF file (angles to radians; lengths stay in file units)."""
    a = Asf(file_name)
    section = None
    bone: dict | None = None
    for n, w in _lines(text):
        k = w[0].lower()
        if k.startswith(":"):
            section = k
            if section in (":fully-specified", ":degrees", ":radians"):
                raise AsfError(file_name, n, "this is an AMC motion, not an ASF skeleton")
            continue
        if section == ":units":
            if k == "length":
                a.length_unit = _num(file_name, n, w[1], "units length")
            elif k == "angle":
                a.angle = w[1].lower()
        elif section == ":root":
            if k == "order":
                a.root_order = [x.lower() for x in w[1:]]
            elif k == "axis":
                a.root_axis = w[1].upper()
            elif k == "position":
                a.root_position = np.array([_num(file_name, n, x, "root position") for x in w[1:4]])
            elif k == "orientation":
                a.root_orientation = np.array([_num(file_name, n, x, "root orientation") for x in w[1:4]])
        elif section == ":bonedata":
            if k == "begin":
                bone = {"line": n, "axis": np.zeros(3), "axis_order": "XYZ", "dof": []}
            elif k == "end":
                if bone is None or "name" not in bone or "direction" not in bone or "length" not in bone:
                    raise AsfError(file_name, n, "a bone block without name, direction or length")
                d = bone["direction"]
                norm = np.linalg.norm(d)
                bone["direction"] = d / norm if norm > 0 else d
                a.bones[bone["name"]] = Bone(**bone)
                bone = None
            elif bone is not None:
                if k == "name":
                    bone["name"] = w[1]
                elif k == "direction":
                    bone["direction"] = np.array([_num(file_name, n, x, "bone direction") for x in w[1:4]])
                elif k == "length":
                    bone["length"] = _num(file_name, n, w[1], "bone length")
                elif k == "axis":
                    bone["axis"] = np.array([_num(file_name, n, x, "bone axis") for x in w[1:4]])
                    bone["axis_order"] = w[4].upper()
                elif k == "dof":
                    bone["dof"] = [x.lower() for x in w[1:]]
        elif section == ":hierarchy":
            if k in ("begin", "end"):
                continue
            for c in w[1:]:
                if c not in a.bones:
                    raise AsfError(file_name, n, f"hierarchy: unknown bone '{c}'")
            a.children.setdefault("root" if k == "root" else w[0], []).extend(w[1:])
    if bone is not None:
        raise AsfError(file_name, bone["line"], "the file ends inside a bone block")
    k = np.pi / 180 if a.angle == "deg" else 1.0
    a.root_orientation = a.root_orientation * k
    for b in a.bones.values():
        b.axis = b.axis * k
    return a


def parse_amc(text: str, asf: Asf, file_name: str = "<amc>") -> tuple[dict[str, np.ndarray], str]:
    """Per bone (and ``root``) its values ``(F, ndof)`` as written, and the angle unit ('deg' or 'rad')."""
    angle = asf.angle
    dofs = {"root": asf.root_order, **{b.name: b.dof for b in asf.bones.values()}}
    frames: list[dict[str, list[float]]] = []
    for n, w in _lines(text):
        k = w[0].lower()
        if k.startswith(":"):
            if k == ":degrees":
                angle = "deg"
            elif k == ":radians":
                angle = "rad"
            elif k in (":root", ":bonedata", ":hierarchy", ":units"):
                raise AsfError(file_name, n, "this is an ASF skeleton, not an AMC motion")
            continue
        if len(w) == 1 and re.fullmatch(r"[+-]?\d+", w[0]):
            frames.append({})
            continue
        if not frames:
            raise AsfError(file_name, n, f"bone values before the first frame number: '{w[0]}'")
        name = "root" if k == "root" else w[0]
        if name not in dofs:
            raise AsfError(file_name, n, f"unknown bone '{w[0]}'")
        if len(w) - 1 != len(dofs[name]):
            raise AsfError(file_name, n, f"bone '{name}' has {len(dofs[name])} dofs, the line gives {len(w) - 1} values")
        frames[-1][name] = [_num(file_name, n, x, f"bone '{name}'") for x in w[1:]]
    if not frames:
        raise AsfError(file_name, 0, "the AMC has no frames")
    out = {}
    for name, d in dofs.items():
        if not d:
            continue
        missing = [i for i, f in enumerate(frames) if name not in f]
        if missing:
            raise AsfError(file_name, 0, f"frame {missing[0] + 1} (in file order) lacks bone '{name}'")
        out[name] = np.array([f[name] for f in frames], dtype=np.float64)
    return out, angle


def _axis_rot(axis: int, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` about x/y/z (0/1/2) by ``angle`` radians ``(...)``."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(np.shape(angle) + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s
    m[..., j, i] = s
    return m


def _applied(axes: list[int], angles: list[np.ndarray], shape: tuple) -> np.ndarray:
    """Rotations applied in the order given, the first first: R = R_last ... R_first, ``shape + (3, 3)``."""
    r = np.broadcast_to(np.eye(3), shape + (3, 3)).copy()
    for ax, an in zip(axes, angles):
        r = _axis_rot(ax, np.broadcast_to(an, shape)) @ r
    return r


def _frame(order: str, angles3: np.ndarray) -> np.ndarray:
    seq = ["XYZ".index(c) for c in order]
    return _applied(seq, [angles3[a] for a in seq], ())


def asf_scale(asf: Asf) -> float:
    """Centimetres per file unit the ASF declares (``:units length L``: 2.54 / L)."""
    return 2.54 / asf.length_unit


@dataclass
class AsfAmc:
    """An ASF/AMC pair read: the joints (a joint per bone, at the bone's start, and ``root``) and their world
    positions ``(F, J, 3)`` in cm."""

    names: list[str]
    parents: list[int]
    positions: np.ndarray
    scale: float

    @property
    def frame_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def joint_count(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)


def read_asf_amc(asf_path: str | Path, amc_path: str | Path, scale: float | None = None) -> AsfAmc:
    """Read a pair and compute every joint's world position per frame (cm; ``scale`` cm per file unit, else
    as the ASF declares)."""
    asf = parse_asf(Path(asf_path).read_text(encoding="utf-8", errors="replace"), str(asf_path))
    values, angle = parse_amc(Path(amc_path).read_text(encoding="utf-8", errors="replace"), asf, str(amc_path))
    s = asf_scale(asf) if scale is None else float(scale)
    k = np.pi / 180 if angle == "deg" else 1.0
    F = next(iter(values.values())).shape[0] if values else 1

    def motion(dof: list[str], v: np.ndarray | None) -> np.ndarray:
        rot = [(i, d) for i, d in enumerate(dof) if d.startswith("r")]
        return _applied(["xyz".index(d[1]) for _, d in rot], [v[:, i] * k for i, _ in rot], (F,))

    root_v = values.get("root")
    pos = np.broadcast_to(asf.root_position, (F, 3)).copy()
    for i, d in enumerate(asf.root_order):
        if d.startswith("t"):
            pos[:, "xyz".index(d[1])] = root_v[:, i]
    pos *= s
    c = _frame(asf.root_axis, asf.root_orientation)
    w_root = c @ motion(asf.root_order, root_v) @ c.T
    names, parents, joint_pos = ["root"], [-1], [pos]
    # (bone name, parent joint index, world rotation of the parent bone, the parent bone's end)
    stack = [(b, 0, w_root, pos) for b in reversed(asf.children.get("root", []))]
    while stack:
        name, parent, w_parent, start = stack.pop()
        bone = asf.bones[name]
        j = len(names)
        names.append(name)
        parents.append(parent)
        joint_pos.append(start)
        c = _frame(bone.axis_order, bone.axis)
        w = w_parent @ c @ motion(bone.dof, values.get(name)) @ c.T
        end = start + np.einsum("fij,j->fi", w, bone.direction * bone.length * s)
        for ch in reversed(asf.children.get(name, [])):
            stack.append((ch, j, w, end))
    return AsfAmc(names, parents, np.stack(joint_pos, axis=1), s)
