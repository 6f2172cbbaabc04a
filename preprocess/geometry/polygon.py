"""Polygons (2D, in the x-z plane) and prisms (a polygon extruded along an axis, 3D).

Signed distance: the distance to the nearest edge, negative inside by the even-odd rule.
Fish-pass baffles are prisms extruded along z from their plan view; lock cross-sections
are prisms extruded along the chamber.
"""

from __future__ import annotations

import numpy as np

from ..errors import PreprocessError
from .base import Geometry

# Which world axes the polygon's (u, v) coordinates are, for each extrusion axis.
_PLANE_AXES = {"z": (0, 1), "y": (0, 2), "x": (1, 2)}
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def _vertices(vertices, owner: str) -> np.ndarray:
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
        raise PreprocessError("vertices must be at least 3 finite (u, v) pairs", owner)
    if np.allclose(v[0], v[-1]):
        v = v[:-1]  # a closing repeat of the first vertex is common in exported outlines
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    if abs(area) == 0.0:
        raise PreprocessError("polygon has zero area", owner)
    return v


def polygon_sdf(v: np.ndarray, p: np.ndarray, chunk: int = 200_000) -> np.ndarray:
    """Signed distance from 2D points ``p`` (N, 2) to the closed polygon ``v`` (E, 2)."""
    a = v
    b = np.roll(v, -1, axis=0)
    ab = b - a
    ab2 = np.einsum("ij,ij->i", ab, ab)
    out = np.empty(len(p))
    for s in range(0, len(p), chunk):
        q = p[s : s + chunk]
        ap = q[:, None, :] - a[None, :, :]
        t = np.clip(np.einsum("nij,ij->ni", ap, ab) / ab2, 0.0, 1.0)
        d = ap - t[..., None] * ab
        dist = np.sqrt(np.min(np.einsum("nij,nij->ni", d, d), axis=1))
        # Even-odd rule with the half-open test (a.y > y) != (b.y > y): a ray through a
        # vertex counts that vertex for exactly one of its two edges.
        ay, by = a[None, :, 1], b[None, :, 1]
        y = q[:, 1:2]
        straddle = (ay > y) != (by > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = a[None, :, 0] + (y - ay) * ab[None, :, 0] / (by - ay)
        crossings = np.count_nonzero(straddle & (q[:, 0:1] < xc), axis=1)
        inside = (crossings % 2) == 1
        out[s : s + chunk] = np.where(inside, -dist, dist)
    return out


def _polygon_area(v):
    return 0.5 * abs(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def _outline_samples(v: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the closed outline ``v`` at most ``spacing`` apart."""
    a, b = v, np.roll(v, -1, axis=0)
    out = []
    for p, q in zip(a, b, strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(q - p) / spacing)))
        t = np.arange(n)[:, None] / n
        out.append(p + t * (q - p))
    return np.concatenate(out)


class Polygon(Geometry):
    """A closed polygon in the x-z plane of a 2D scene; ``vertices`` are ``(x, z)`` pairs
    in order (either orientation)."""

    _exact_sdf = True

    def __init__(self, vertices, name: str | None = None):
        super().__init__(name)
        self.vertices = _vertices(vertices, self.name)

    def bounds(self, dim):
        v3 = np.column_stack(
            [self.vertices[:, 0], np.zeros(len(self.vertices)), self.vertices[:, 1]]
        )
        w = v3 @ self._A.T + self._t
        return w.min(axis=0), w.max(axis=0)

    def _local_sdf(self, q, dim):
        if dim != 2:
            raise PreprocessError("Polygon is a 2D shape; use Prism in a 3D scene", self.name)
        return polygon_sdf(self.vertices, q[:, [0, 2]])

    def volume(self, dim):
        return _polygon_area(self.vertices) * self._scale**2

    def surface_samples(self, dp: float, dim: int) -> np.ndarray:
        """The outline at most dp/2 apart, world coordinates (y = 0 plane)."""
        uv = _outline_samples(self.vertices, 0.5 * dp / self._scale)
        local = np.column_stack([uv[:, 0], np.zeros(len(uv)), uv[:, 1]])
        return local @ self._A.T + self._t


class Prism(Geometry):
    """A polygon extruded along ``axis`` ('x', 'y' or 'z') over ``extent = (a, b)``.

    The polygon's ``(u, v)`` coordinates are (x, y) for axis 'z', (x, z) for axis 'y' and
    (y, z) for axis 'x'. In a 2D scene a prism along 'y' is its polygon.
    """

    _exact_sdf = True

    def __init__(self, vertices, axis: str = "z", extent=(0.0, 1.0), name: str | None = None):
        super().__init__(name)
        if axis not in _PLANE_AXES:
            raise PreprocessError(f"axis must be 'x', 'y' or 'z', got {axis!r}", self.name)
        self.vertices = _vertices(vertices, self.name)
        self.axis = axis
        a, b = (float(x) for x in extent)
        if not (np.isfinite(a) and np.isfinite(b) and b > a):
            raise PreprocessError(f"extent must be (a, b) with b > a, got {extent!r}", self.name)
        self.extent = (a, b)

    def _local_vertices3(self):
        u, v = _PLANE_AXES[self.axis]
        k = _AXIS_INDEX[self.axis]
        out = []
        for e in self.extent:
            p = np.zeros((len(self.vertices), 3))
            p[:, u], p[:, v] = self.vertices[:, 0], self.vertices[:, 1]
            p[:, k] = e
            out.append(p)
        return np.vstack(out)

    def bounds(self, dim):
        w = self._local_vertices3() @ self._A.T + self._t
        return w.min(axis=0), w.max(axis=0)

    def _local_sdf(self, q, dim):
        u, v = _PLANE_AXES[self.axis]
        d2 = polygon_sdf(self.vertices, q[:, [u, v]])
        if dim == 2:
            if self.axis != "y":
                raise PreprocessError("in a 2D scene a Prism must be extruded along 'y'", self.name)
            return d2
        a, b = self.extent
        c = 0.5 * (a + b)
        da = np.abs(q[:, _AXIS_INDEX[self.axis]] - c) - 0.5 * (b - a)
        # Exact distance to an extrusion (Quilez): inside part plus outside corner part.
        return np.minimum(np.maximum(d2, da), 0.0) + np.hypot(
            np.maximum(d2, 0.0), np.maximum(da, 0.0)
        )

    def surface_samples(self, dp: float, dim: int) -> np.ndarray:
        """Side walls and both caps at most dp/2 apart, world coordinates."""
        s = 0.5 * dp / self._scale
        u, v = _PLANE_AXES[self.axis]
        k = _AXIS_INDEX[self.axis]
        a, b = self.extent
        ring = _outline_samples(self.vertices, s)
        nax = max(1, int(np.ceil((b - a) / s)))
        heights = a + (b - a) * np.arange(nax + 1) / nax
        # Caps: the cap's lattice of spacing s inside the polygon, plus its outline.
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        gu, gv = np.meshgrid(np.arange(lo[0], hi[0] + s, s), np.arange(lo[1], hi[1] + s, s))
        grid = np.column_stack([gu.ravel(), gv.ravel()])
        cap = grid[polygon_sdf(self.vertices, grid) < 0]
        parts = []
        for h in heights:
            parts.append((ring, h))
        for h in (a, b):
            parts.append((cap, h))
        out = []
        for uv, h in parts:
            p = np.zeros((len(uv), 3))
            p[:, u], p[:, v], p[:, k] = uv[:, 0], uv[:, 1], h
            out.append(p)
        return np.concatenate(out) @ self._A.T + self._t

    def volume(self, dim):
        area = _polygon_area(self.vertices) * self._scale**2
        return area if dim == 2 else area * (self.extent[1] - self.extent[0]) * self._scale

    def min_feature(self, dim):
        # The polygon's own thinnest part has no cheap exact value; the scene estimates it
        # from the lattice. The extrusion length is exact.
        return None if dim == 2 else (self.extent[1] - self.extent[0]) * self._scale
