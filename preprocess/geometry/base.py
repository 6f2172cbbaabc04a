"""Common behaviour of every geometry: naming, placement (translate/rotate/scale) and the
queries the scene asks of it.

A geometry is defined once in its own local frame and placed in the world by an affine map
``world = A @ local + t``. Moving, turning or scaling an object only changes ``A`` and ``t``
(a new object is returned; the original is untouched), so a mesh or a raster is never
remeshed. Queries are always in world coordinates and vectorised over ``(N, 3)`` arrays.
"""

from __future__ import annotations

import copy
import itertools

import numpy as np

from ..errors import PreprocessError

_counter = itertools.count(1)


def _as_vec3(v, what: str, owner: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise PreprocessError(f"{what} must be 3 finite numbers (x, y, z), got {v!r}", owner)
    return a


def rotation_matrix(angle_deg: float, axis) -> np.ndarray:
    """Right-handed rotation by ``angle_deg`` degrees about ``axis`` (Rodrigues)."""
    axis = np.asarray(axis, dtype=float)
    n = np.linalg.norm(axis)
    if n == 0 or not np.isfinite(n):
        raise PreprocessError(f"rotation axis must be a non-zero vector, got {axis!r}")
    k = axis / n
    a = np.deg2rad(angle_deg)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * (kx @ kx)


def apply_linear(M: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``points @ M.T`` for (N, 3) points. einsum rather than matmul: a 3 x 3 product
    through a threaded BLAS is several times slower on busy machines."""
    return np.einsum("ij,nj->ni", M, points)


class Geometry:
    """Base class. Subclasses implement the ``_local_*`` hooks or override the world queries.

    World queries used by the scene (``dim`` is 2 or 3; 2D scenes are the y = 0 section,
    x-z plane, z up; ``dp`` is the particle spacing, used only by geometries that are
    defined at a resolution, such as point clouds):

    - ``bounds(dim)``: world bounding box ``(lo, hi)`` or ``None`` if unbounded,
    - ``contains(points, dim, dp)``: inside test (the solid or fluid region),
    - ``signed_distance(points, dim, dp)``: distance to the surface, negative inside,
    - ``layer_distance(points, dim, dp)``: the distance boundary layers are cut by
      (the signed distance, except where a shape wants sharp corners),
    - ``normals(points, dim, dp)``: outward unit normal of the nearest surface point.
    """

    #: Whether anisotropic (per-axis) scaling is allowed. Distances of analytic shapes are
    #: only exact under a similarity (rotation + uniform scale + translation).
    _anisotropic_ok = False
    #: Whether ``signed_distance`` and ``layer_distance`` are exact distance fields
    #: (1-Lipschitz), which lets the lattice skip whole blocks (``Lattice.select``).
    _exact_sdf = False

    def __init__(self, name: str | None = None):
        if name is not None and (not isinstance(name, str) or not name):
            raise PreprocessError(f"name must be a non-empty string, got {name!r}")
        self.name = name or f"{type(self).__name__}#{next(_counter)}"
        self._A = np.eye(3)
        self._t = np.zeros(3)
        self._cache: dict = {}

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"

    # ------------------------------------------------------------------ placement
    def _placed(self, A: np.ndarray, t: np.ndarray) -> Geometry:
        new = copy.copy(self)
        new._A = A @ self._A
        new._t = A @ self._t + t
        new._cache = {}
        return new

    def _center(self, center) -> np.ndarray:
        if center is not None:
            return _as_vec3(center, "center", self.name)
        b = self.bounds(3)
        if b is None:
            return self._t.copy()
        lo, hi = b
        # Half-unbounded shapes (a DEM is solid downwards) turn about their finite side.
        mid = np.where(
            np.isfinite(lo) & np.isfinite(hi),
            0.5 * (lo + hi),
            np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi, self._t)),
        )
        return mid

    def translate(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> Geometry:
        """A copy moved by ``(dx, dy, dz)`` metres."""
        return self._placed(np.eye(3), _as_vec3((dx, dy, dz), "translation", self.name))

    def rotate(self, angle: float, axis=(0.0, 0.0, 1.0), center=None) -> Geometry:
        """A copy turned by ``angle`` degrees (right-handed) about ``axis`` through
        ``center`` (default: the centre of the bounding box)."""
        c = self._center(center)
        R = rotation_matrix(float(angle), axis)
        return self._placed(R, c - R @ c)

    def scale(self, factor, center=None) -> Geometry:
        """A copy scaled by ``factor`` about ``center`` (default: bounding-box centre).
        ``factor`` is a number, or ``(sx, sy, sz)`` for meshes, point clouds and DEMs."""
        f = np.asarray(factor, dtype=float).reshape(-1)
        if f.size == 1:
            f = np.repeat(f, 3)
        if f.shape != (3,) or not np.all(np.isfinite(f)) or np.any(f <= 0):
            raise PreprocessError(
                f"scale factor must be a positive number or three, got {factor!r}", self.name
            )
        if not self._anisotropic_ok and not np.allclose(f, f[0]):
            raise PreprocessError(
                f"{type(self).__name__} takes only a uniform scale (distances would no longer "
                "be exact); change its size parameters instead",
                self.name,
            )
        c = self._center(center)
        S = np.diag(f)
        return self._placed(S, c - S @ c)

    # ------------------------------------------------------------------ frames
    @property
    def _scale(self) -> float:
        return float(abs(np.linalg.det(self._A)) ** (1.0 / 3.0))

    def _to_local(self, points: np.ndarray) -> np.ndarray:
        Ainv = self._cache.get("Ainv")
        if Ainv is None:
            Ainv = self._cache["Ainv"] = np.linalg.inv(self._A)
        d = points - self._t if np.any(self._t) else points
        if np.array_equal(Ainv, np.eye(3)):
            return d
        return apply_linear(Ainv, d)

    def _check_2d_placement(self) -> None:
        """A 2D scene is the y = 0 section: only turns about y keep a shape in that plane."""
        A = self._A
        if (
            abs(A[0, 1]) > 1e-12
            or abs(A[2, 1]) > 1e-12
            or abs(A[1, 0]) > 1e-12
            or abs(A[1, 2]) > 1e-12
        ):
            raise PreprocessError(
                "in a 2D scene (x-z plane) geometries may only be rotated about the y axis",
                self.name,
            )

    # ------------------------------------------------------------------ queries
    def bounds(self, dim: int):
        raise NotImplementedError

    def signed_distance(self, points: np.ndarray, dim: int, dp: float) -> np.ndarray:
        """Signed distance to the surface in metres (negative inside), for analytic shapes
        exact under a similarity placement."""
        if dim == 2:
            self._check_2d_placement()
        return self._scale * self._local_sdf(self._to_local(points), dim)

    def contains(self, points: np.ndarray, dim: int, dp: float) -> np.ndarray:
        return self.signed_distance(points, dim, dp) < 0.0

    def layer_distance(self, points: np.ndarray, dim: int, dp: float) -> np.ndarray:
        return self.signed_distance(points, dim, dp)

    def normals(self, points: np.ndarray, dim: int, dp: float) -> np.ndarray:
        """Outward unit normal of the nearest surface point: the gradient of the signed
        distance by central differences (exact distance fields have unit gradients; the
        step is small against dp and large against float64 rounding of the coordinates)."""
        points = np.asarray(points, dtype=float)
        step = 1e-3 * dp
        g = np.zeros_like(points)
        axes = (0, 2) if dim == 2 else (0, 1, 2)
        for ax in axes:
            e = np.zeros(3)
            e[ax] = step
            g[:, ax] = (
                self.signed_distance(points + e, dim, dp)
                - self.signed_distance(points - e, dim, dp)
            ) / (2 * step)
        n = np.linalg.norm(g, axis=1, keepdims=True)
        # On a medial axis (centre of a sphere) the gradient vanishes: no direction is
        # better than another, so leave the normal zero rather than invent one.
        return np.divide(g, n, out=np.zeros_like(g), where=n > 1e-12)

    def volume(self, dim: int) -> float:
        """Analytic volume (area in 2D) of the placed shape, where the shape has one."""
        raise PreprocessError(f"{type(self).__name__} has no analytic volume", self.name)

    def min_feature(self, dim: int) -> float | None:
        """Smallest dimension of the shape in metres (None where it is unbounded)."""
        return None

    def _local_sdf(self, q: np.ndarray, dim: int) -> np.ndarray:
        raise NotImplementedError
