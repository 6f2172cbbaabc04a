"""Point clouds: a hull given as points (XYZ with optional normals), like the report's
ship hull. The surface is the points themselves; the inside is found by the flood fill of
``floodfill.py`` at the scene's dp from a seed (default: the centroid of the points)."""

from __future__ import annotations

import os

import numpy as np
from scipy.spatial import cKDTree

from ..errors import PreprocessError
from ..floodfill import FloodGrid
from .base import Geometry


class PointCloud(Geometry):
    """``PointCloud(path)`` reads whitespace- or comma-separated ``x y z [nx ny nz]`` rows
    (``#`` comments allowed); ``PointCloud(points=..., normals=...)`` takes arrays.

    Normals, where given, point out of the hull; they are needed for more than one
    boundary layer (layers are the points shifted along them by multiples of dp).
    ``seed`` is a point inside the hull for the flood fill.
    """

    _anisotropic_ok = True

    def __init__(self, path=None, *, points=None, normals=None, seed=None, name: str | None = None):
        super().__init__(name or (os.path.basename(os.fspath(path)) if path else None))
        if path is not None:
            path = os.fspath(path)
            try:
                data = np.loadtxt(
                    path, comments="#", delimiter=None if not _has_commas(path) else ",", ndmin=2
                )
            except (OSError, ValueError) as err:
                raise PreprocessError(
                    f"cannot read point cloud {path!r}: {err}", self.name
                ) from None
            if data.shape[1] not in (3, 6):
                raise PreprocessError(
                    f"point cloud {path!r} has {data.shape[1]} columns; expected 3 (x y z) "
                    "or 6 (x y z nx ny nz)",
                    self.name,
                )
            points = data[:, :3]
            normals = data[:, 3:] if data.shape[1] == 6 else None
        if points is None:
            raise PreprocessError("give a file path or points", self.name)
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
            raise PreprocessError("points must be a non-empty (N, 3) finite array", self.name)
        self.points = p
        if normals is not None:
            n = np.asarray(normals, dtype=float)
            if n.shape != p.shape or not np.all(np.isfinite(n)):
                raise PreprocessError("normals must be finite and shaped like points", self.name)
            ln = np.linalg.norm(n, axis=1)
            if np.any(ln == 0):
                raise PreprocessError(f"{np.count_nonzero(ln == 0)} normals are zero", self.name)
            n = n / ln[:, None]
        self.point_normals = None if normals is None else n
        self.seed = None if seed is None else np.asarray(seed, dtype=float)

    # ---------------------------------------------------------------- world data
    @property
    def world_points(self) -> np.ndarray:
        return self.points @ self._A.T + self._t

    @property
    def world_normals(self) -> np.ndarray | None:
        if self.point_normals is None:
            return None
        n = self.point_normals @ np.linalg.inv(self._A)  # inverse transpose, row vectors
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def world_seed(self) -> np.ndarray:
        if self.seed is None:
            return self.world_points.mean(axis=0)
        return self._A @ self.seed + self._t

    def bounds(self, dim):
        w = self.world_points
        return w.min(axis=0), w.max(axis=0)

    def flood(self, dp: float, dim: int, origin=(0.0, 0.0, 0.0)) -> FloodGrid:
        key = ("flood", dp, dim, tuple(origin))
        if key not in self._cache:
            self._cache[key] = FloodGrid(
                self.world_points, dp, dim, self.world_seed(), origin, self.name
            )
        return self._cache[key]

    def _tree(self):
        if "tree" not in self._cache:
            self._cache["tree"] = cKDTree(self.world_points)
        return self._cache["tree"]

    # ---------------------------------------------------------------- queries
    def contains(self, points, dim, dp):
        return self.flood(dp, dim).inside(points)

    def hull_distance(self, points) -> np.ndarray:
        d, _ = self._tree().query(points, k=1, workers=-1)
        return d

    def signed_distance(self, points, dim, dp):
        d = self.hull_distance(points)
        return np.where(self.contains(points, dim, dp), -d, d)

    def min_feature(self, dim):
        lo, hi = self.bounds(3)
        ext = (hi - lo)[[0, 2]] if dim == 2 else hi - lo
        return float(np.min(ext))


def _has_commas(path: str) -> bool:
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            s = line.strip()
            if s and not s.startswith("#"):
                return "," in s
    return False
