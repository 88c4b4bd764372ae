"""Geometry of ROS messages: quaternions, rigid transforms, the tf tree, and 8 box corners as a yaw box.

Pure functions and small value classes, no I/O. Axes are REP 103 (x forward, y left, z up); frame names are
tf's, compared without a leading "/" (tf2 drops it too).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ingest.frames import normalise_angle
from kb.records import Box

MAP_FRAME = "map"


def frame_name(frame_id: str) -> str:
    """A tf frame id without its leading "/" (tf2 treats "/map" and "map" as the same frame).

    >>> frame_name("/map")
    'map'
    """
    return frame_id.lstrip("/")


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The yaw (rotation about z, the Z of a ZYX decomposition) of a quaternion, which need not be unit.

    The formula is homogeneous in the quaternion, so no normalisation is needed; the zero quaternion (ROS's
    default-constructed orientation) gives 0.

    >>> round(yaw_of_quaternion(0.0, 0.0, math.sin(0.5), math.cos(0.5)), 12)
    1.0
    """
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_of_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by `yaw` about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def rotation_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The 3×3 rotation of a quaternion, normalised first; the zero quaternion is taken as the identity."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm < 1e-12:
        return np.eye(3)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass(frozen=True)
class Transform:
    """A rigid transform: `apply(p) = rotation @ p + translation` (a child frame's pose in its parent frame)."""

    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def of(cls, translation: Sequence[float], quaternion: Sequence[float]) -> Transform:
        """From a geometry_msgs translation (x, y, z) and rotation (x, y, z, w)."""
        return cls(rotation_matrix(*quaternion), np.asarray(translation, dtype=float))

    def compose(self, other: Transform) -> Transform:
        """`self ∘ other`: first `other`, then `self` (parent←child composed with child←grandchild)."""
        return Transform(self.rotation @ other.rotation, self.rotation @ other.translation + self.translation)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Points (n×3, or one 3-vector) of the child frame in the parent frame."""
        return np.asarray(points @ self.rotation.T + self.translation)

    @property
    def yaw(self) -> float:
        """The heading of the child frame's x axis in the parent's x-y plane."""
        return math.atan2(float(self.rotation[1, 0]), float(self.rotation[0, 0]))


class TfTree:
    """The latest transform of each frame from its parent, as `/tf` and `/tf_static` tell them.

    >>> tree = TfTree()
    >>> tree.set("map", "odom", Transform.of((1, 0, 0), (0, 0, 0, 1)))
    >>> tree.set("odom", "base_link", Transform.of((0, 2, 0), (0, 0, 0, 1)))
    >>> tree.lookup("base_link").translation.tolist()
    [1.0, 2.0, 0.0]
    """

    MAX_DEPTH = 32
    """Longer parent chains (or cycles, which tf forbids) are not followed."""
    MAX_FRAMES = 1000

    def __init__(self) -> None:
        self._parents: dict[str, tuple[str, Transform]] = {}

    def set(self, parent: str, child: str, transform: Transform) -> None:
        parent, child = frame_name(parent), frame_name(child)
        if not parent or not child or parent == child:
            return
        if child not in self._parents and len(self._parents) >= self.MAX_FRAMES:
            return
        self._parents[child] = (parent, transform)

    def parent(self, frame: str) -> str | None:
        entry = self._parents.get(frame_name(frame))
        return None if entry is None else entry[0]

    def frames(self) -> list[str]:
        """Every frame that has a parent, in the order first heard of."""
        return list(self._parents)

    def lookup(self, frame: str, target: str = MAP_FRAME) -> Transform | None:
        """The pose of `frame` in `target` (which must be one of its ancestors), or None when tf cannot tell."""
        frame, target = frame_name(frame), frame_name(target)
        result = Transform()
        for _ in range(self.MAX_DEPTH):
            if frame == target:
                return result
            entry = self._parents.get(frame)
            if entry is None:
                return None
            frame, step = entry
            result = step.compose(result)
        return None


# ---------------------------------------------------------------- corners -> yaw box

OPEN3D_SIGNS = 0.5 * np.array(
    [[-1, -1, -1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1], [1, 1, 1], [-1, 1, 1], [1, -1, 1], [1, 1, -1]], dtype=float
)
"""Open3D `get_box_points()` order: corner i = centre + OPEN3D_SIGNS[i] · (the three edge vectors)."""

FAST_PATH_TOLERANCE = 0.1
"""The Open3D order is taken as it is when it fits with an RMS residual under this fraction of the mean edge."""


def _all_labelings() -> np.ndarray:
    """Every way to give the 8 points the 8 sign patterns, up to the box's symmetries (840 of them).

    Point 0 is some corner; call it (−,−,−) (a reflection of the axes). Its three neighbours are any three of
    the other seven, taken as the x, y, z edges in increasing index order (a permutation of the axes); the
    remaining four points take the remaining four patterns in any order.
    """
    patterns = [tuple(row) for row in OPEN3D_SIGNS]
    base = patterns[0]
    neighbours = [p for p in patterns if sum(a != b for a, b in zip(p, base, strict=True)) == 1]
    neighbours.sort(key=lambda p: [a != b for a, b in zip(p, base, strict=True)].index(True))
    rest = [p for p in patterns if p != base and p not in neighbours]
    rows = []
    for chosen in itertools.combinations(range(1, 8), 3):
        others = [i for i in range(1, 8) if i not in chosen]
        for order in itertools.permutations(others):
            labeling = {base: 0}
            labeling.update(zip(neighbours, chosen, strict=True))
            labeling.update(zip(rest, order, strict=True))
            rows.append([labeling[p] for p in patterns])
    return np.array(rows, dtype=int)


_LABELINGS = _all_labelings()


def _fit_edges(centred: np.ndarray, signs: np.ndarray) -> tuple[np.ndarray, float]:
    """The least-squares parallelepiped for points labelled with `signs`: edge vectors (rows) and RMS residual.

    With `signs` (8×3, entries ±½), `centred ≈ signs @ edges`; since `signsᵀ signs = 2 I`, the least-squares
    edges are `½ signsᵀ centred`.
    """
    edges = 0.5 * signs.T @ centred
    residual = centred - signs @ edges
    return edges, float(np.sqrt(np.mean(residual * residual)))


def fit_edges(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The centre and the three edge vectors (rows) of the box that best fits 8 corners given in any order.

    The Open3D order is tried first; when it does not fit (another order, or shuffled points), every labeling
    of the points is tried and the one with the least residual is kept.
    """
    centre = corners.mean(axis=0)
    centred = corners - centre
    edges, rms = _fit_edges(centred, OPEN3D_SIGNS)
    scale = float(np.linalg.norm(edges, axis=1).mean())
    if rms <= FAST_PATH_TOLERANCE * scale:
        return centre, edges
    labelled = centred[_LABELINGS]  # (840, 8, 3): point coordinates per sign pattern
    all_edges = 0.5 * np.einsum("ks,nkd->nsd", OPEN3D_SIGNS, labelled)
    residuals = labelled - np.einsum("ks,nsd->nkd", OPEN3D_SIGNS, all_edges)
    best = int(np.argmin(np.einsum("nkd,nkd->n", residuals, residuals)))
    return centre, all_edges[best]


def _unit_axes(edges: np.ndarray) -> np.ndarray:
    """Unit vectors along the edges; an edge of (nearly) no length gets the normal of the other two."""
    lengths = np.linalg.norm(edges, axis=1)
    axes = np.zeros((3, 3))
    scale = max(float(lengths.max()), 1e-12)
    for i in range(3):
        if lengths[i] > 1e-6 * scale:
            axes[i] = edges[i] / lengths[i]
    for i in range(3):
        if lengths[i] <= 1e-6 * scale:
            normal = np.cross(axes[(i + 1) % 3], axes[(i + 2) % 3])
            norm = float(np.linalg.norm(normal))
            axes[i] = normal / norm if norm > 0 else np.eye(3)[i]
    return axes


def box_from_corners(corners: Sequence[Sequence[float]]) -> Box:
    """The yaw box of 8 box corners given in the map frame (Open3D order, or any order).

    The box's vertical axis is the edge direction most aligned with the map's z; its size along that axis is
    `sz`. The other two edges give the footprint: `yaw` is the heading of the longer one in the map's x-y plane,
    normalised to (−π/2, π/2] (a rectangle is the same turned by π), and `sx ≥ sy`. Noisy or slightly
    non-rectangular corners give the least-squares box.

    Raises:
        ValueError: not 8 corners of 3 finite numbers.

    >>> corners = OPEN3D_SIGNS[:, [0, 2, 1]] * (2.0, 1.0, 0.5)  # Open3D's y (camera up) is the map's z
    >>> box = box_from_corners(corners)
    >>> [round(v, 6) + 0.0 for v in (box.x, box.y, box.z, box.yaw, box.sx, box.sy, box.sz)]
    [0.0, 0.0, 0.0, 0.0, 2.0, 1.0, 0.5]
    """
    points = np.asarray(corners, dtype=float)
    if points.shape != (8, 3):
        raise ValueError(f"expected 8 corners of (x, y, z); got an array of shape {points.shape}")
    if not np.isfinite(points).all():
        raise ValueError("the corners hold a NaN or an infinity")
    centre, edges = fit_edges(points)
    lengths = np.linalg.norm(edges, axis=1)
    axes = _unit_axes(edges)
    vertical = int(np.argmax(np.abs(axes[:, 2])))
    a, b = (i for i in range(3) if i != vertical)
    # Headings of the two horizontal edges; modulo π/2 they are the same direction of a rectangle, so their
    # circular mean is taken on 4θ (weighted by how horizontal each edge is).
    headings = [math.atan2(axes[i, 1], axes[i, 0]) for i in (a, b)]
    weights = [math.hypot(axes[i, 0], axes[i, 1]) for i in (a, b)]
    s = sum(w * math.sin(4 * h) for w, h in zip(weights, headings, strict=True))
    c = sum(w * math.cos(4 * h) for w, h in zip(weights, headings, strict=True))
    axis = math.atan2(s, c) / 4 if (s or c) else 0.0
    # The edge nearer to `axis` (modulo π) lies along it; the other is across.
    along, across = (a, b) if abs(math.sin(headings[0] - axis)) <= abs(math.sin(headings[1] - axis)) else (b, a)
    sx, sy, yaw = float(lengths[along]), float(lengths[across]), axis
    if sy > sx:
        sx, sy, yaw = sy, sx, axis + math.pi / 2
    yaw = normalise_angle(yaw)
    if yaw <= -math.pi / 2 + 1e-12 or yaw > math.pi / 2:
        yaw = normalise_angle(yaw + math.pi)
    return Box(
        x=float(centre[0]),
        y=float(centre[1]),
        z=float(centre[2]),
        yaw=yaw + 0.0,
        sx=sx,
        sy=sy,
        sz=float(lengths[vertical]),
    )
