"""Analytic shapes: Box, Sphere, Cylinder and Plane, each with an exact signed distance.

In a 2D scene (the y = 0 section, x-z plane) a Box is the rectangle of its x and z ranges
(its y range is ignored), a Sphere is the circle of its centre and radius, and a Cylinder
must have its axis along y and is the circle of its cross-section.
"""

from __future__ import annotations

import numpy as np

from ..errors import PreprocessError, fmt
from .base import Geometry, _as_vec3, apply_linear


def _positive(value, what: str, owner: str) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise PreprocessError(f"{what} must be a positive number, got {value!r}", owner)
    return v


class Box(Geometry):
    """Axis-aligned box between corners ``lo`` and ``hi`` (before any rotation).

    ``lo``/``hi`` are ``(x, y, z)``, or ``(x, z)`` for a 2D rectangle. Boundary layers of a
    box keep sharp edges and corners (they are cut by the Chebyshev distance), as a tank
    wall built from bricks would.
    """

    _exact_sdf = True

    def __init__(self, lo, hi, name: str | None = None):
        super().__init__(name)
        lo = np.asarray(lo, dtype=float).reshape(-1)
        hi = np.asarray(hi, dtype=float).reshape(-1)
        if lo.shape == (2,) and hi.shape == (2,):
            # A 2D rectangle (x, z): its y range plays no part in a 2D scene.
            lo = np.array([lo[0], -0.5, lo[1]])
            hi = np.array([hi[0], 0.5, hi[1]])
        lo = _as_vec3(lo, "lo", self.name)
        hi = _as_vec3(hi, "hi", self.name)
        if np.any(hi <= lo):
            raise PreprocessError(f"hi {fmt(hi)} must exceed lo {fmt(lo)} on every axis", self.name)
        self.lo, self.hi = lo, hi

    def _corners(self) -> np.ndarray:
        c = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
        local = self.lo + c * (self.hi - self.lo)
        return local @ self._A.T + self._t

    def bounds(self, dim):
        w = self._corners()
        return w.min(axis=0), w.max(axis=0)

    def _excess(self, q, dim):
        c = 0.5 * (self.lo + self.hi)
        hs = 0.5 * (self.hi - self.lo)
        d = np.abs(q - c) - hs
        return d[:, [0, 2]] if dim == 2 else d

    def _local_sdf(self, q, dim):
        d = self._excess(q, dim)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return outside + inside

    def layer_distance(self, points, dim, dp):
        if dim == 2:
            self._check_2d_placement()
        return self._scale * self._excess(self._to_local(points), dim).max(axis=1)

    def normals(self, points, dim, dp):
        """The gradient of the exact distance, in closed form (outside: from the nearest
        point of the box; inside: the nearest face's normal)."""
        if dim == 2:
            self._check_2d_placement()
        q = self._to_local(points)
        c = 0.5 * (self.lo + self.hi)
        d = np.abs(q - c) - 0.5 * (self.hi - self.lo)
        if dim == 2:
            d[:, 1] = -np.inf
        sgn = np.where(q >= c, 1.0, -1.0)
        v = np.maximum(d, 0.0) * sgn
        inside = d.max(axis=1) <= 0
        ax = np.argmax(d[inside], axis=1)
        vi = np.zeros((inside.sum(), 3))
        vi[np.arange(len(ax)), ax] = sgn[inside][np.arange(len(ax)), ax]
        v[inside] = vi
        n = apply_linear(self._A / self._scale, v)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def volume(self, dim):
        e = (self.hi - self.lo) * self._scale
        return float(e[0] * e[2]) if dim == 2 else float(np.prod(e))

    def min_feature(self, dim):
        e = (self.hi - self.lo) * self._scale
        return float(min(e[0], e[2]) if dim == 2 else e.min())


class Sphere(Geometry):
    """Sphere (a circle in 2D) of ``radius`` about ``center``."""

    _exact_sdf = True

    def __init__(self, center, radius: float, name: str | None = None):
        super().__init__(name)
        self.center = _as_vec3(center, "center", self.name)
        self.radius = _positive(radius, "radius", self.name)

    def bounds(self, dim):
        c = self._A @ self.center + self._t
        r = self.radius * self._scale
        return c - r, c + r

    def _local_sdf(self, q, dim):
        d = q - self.center
        if dim == 2:
            d = d[:, [0, 2]]
        return np.linalg.norm(d, axis=1) - self.radius

    def normals(self, points, dim, dp):
        v = np.asarray(points, dtype=float) - self.world_center
        if dim == 2:
            v[:, 1] = 0.0
        n = np.linalg.norm(v, axis=1, keepdims=True)
        return np.divide(v, n, out=np.zeros_like(v), where=n > 0)

    def volume(self, dim):
        r = self.radius * self._scale
        return float(np.pi * r**2) if dim == 2 else float(4.0 / 3.0 * np.pi * r**3)

    def min_feature(self, dim):
        return 2.0 * self.radius * self._scale

    @property
    def world_center(self) -> np.ndarray:
        return self._A @ self.center + self._t

    @property
    def world_radius(self) -> float:
        return self.radius * self._scale


class Cylinder(Geometry):
    """Closed (capped) cylinder of ``radius`` and ``length`` centred on ``center`` with its
    axis along ``axis``. In 2D the axis must be y and the cylinder is a circle."""

    _exact_sdf = True

    def __init__(
        self, center, radius: float, length: float, axis=(0.0, 0.0, 1.0), name: str | None = None
    ):
        super().__init__(name)
        self.center = _as_vec3(center, "center", self.name)
        self.radius = _positive(radius, "radius", self.name)
        self.length = _positive(length, "length", self.name)
        a = _as_vec3(axis, "axis", self.name)
        n = np.linalg.norm(a)
        if n == 0:
            raise PreprocessError("axis must be a non-zero vector", self.name)
        self.axis = a / n

    def bounds(self, dim):
        c = self._A @ self.center + self._t
        a = self._A @ self.axis
        a = a / np.linalg.norm(a)
        r = self.radius * self._scale
        half = 0.5 * self.length * self._scale
        # Extent of a disc of radius r normal to a along each axis is r*sqrt(1 - a_i^2).
        ext = np.abs(a) * half + r * np.sqrt(np.clip(1.0 - a**2, 0.0, 1.0))
        return c - ext, c + ext

    def _local_sdf(self, q, dim):
        d = q - self.center
        if dim == 2:
            if abs(abs(self.axis[1]) - 1.0) > 1e-12:
                raise PreprocessError(
                    "in a 2D scene a Cylinder must have its axis along y (a circle in x-z)",
                    self.name,
                )
            return np.hypot(d[:, 0], d[:, 2]) - self.radius
        u = d @ self.axis
        radial = np.linalg.norm(d - u[:, None] * self.axis, axis=1)
        dr = radial - self.radius
        da = np.abs(u) - 0.5 * self.length
        return np.minimum(np.maximum(dr, da), 0.0) + np.hypot(
            np.maximum(dr, 0.0), np.maximum(da, 0.0)
        )

    def signed_distance(self, points, dim, dp):
        if dim == 2:
            # The axis must be y in the world frame, whatever the placement did to it.
            a = self._A @ self.axis
            if abs(abs(a[1]) / np.linalg.norm(a) - 1.0) > 1e-12:
                raise PreprocessError(
                    "in a 2D scene a Cylinder must have its axis along y (a circle in x-z)",
                    self.name,
                )
        return super().signed_distance(points, dim, dp)

    def volume(self, dim):
        r = self.radius * self._scale
        if dim == 2:
            return float(np.pi * r**2)
        return float(np.pi * r**2 * self.length * self._scale)

    def min_feature(self, dim):
        d = 2 * self.radius * self._scale
        return d if dim == 2 else min(d, self.length * self._scale)


class Plane(Geometry):
    """Half-space bounded by the plane through ``point`` with unit ``normal``; the inside
    is the side the normal points away from (a floor has normal (0, 0, 1) and is solid
    below). Unbounded: the scene cuts it to the domain."""

    _exact_sdf = True

    def __init__(self, point, normal, name: str | None = None):
        super().__init__(name)
        self.point = _as_vec3(point, "point", self.name)
        n = _as_vec3(normal, "normal", self.name)
        if np.linalg.norm(n) == 0:
            raise PreprocessError("normal must be a non-zero vector", self.name)
        self.normal = n / np.linalg.norm(n)

    def bounds(self, dim):
        return None

    def _center(self, center):
        if center is not None:
            return _as_vec3(center, "center", self.name)
        return self._A @ self.point + self._t

    def _local_sdf(self, q, dim):
        if dim == 2 and abs(self.normal[1]) > 1e-12:
            raise PreprocessError("in a 2D scene a Plane's normal must lie in x-z", self.name)
        return (q - self.point) @ self.normal
