"""Digital elevation models: a regular raster of bed heights z(x, y), solid below.

Read from an ESRI ASCII grid (``.asc``: ``ncols``, ``nrows``, ``xllcorner``/``xllcenter``,
``yllcorner``/``yllcenter``, ``cellsize``, optional ``NODATA_value``; rows north to south)
or from XYZ points that form a regular raster (any order). Heights between nodes are
bilinear; beyond the raster the edge values continue.
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import PreprocessError, where_file
from .base import Geometry


def _read_asc(path: str, name: str):
    header = {}
    with open(path, encoding="ascii", errors="replace") as fh:
        lines = fh.readlines()
    k = 0
    while k < len(lines):
        parts = lines[k].split()
        if len(parts) == 2 and parts[0][0].isalpha():
            header[parts[0].lower()] = float(parts[1])
            k += 1
        else:
            break
    for req in ("ncols", "nrows", "cellsize"):
        if req not in header:
            raise PreprocessError(f"ASCII grid {path!r} lacks the header field {req!r}", name)
    nc, nr, cs = int(header["ncols"]), int(header["nrows"]), header["cellsize"]
    try:
        z = np.array(" ".join(lines[k:]).split(), dtype=float)
    except ValueError as err:
        raise PreprocessError(f"ASCII grid {path!r} has a non-numeric value: {err}", name) from None
    if z.size != nc * nr:
        raise PreprocessError(
            f"ASCII grid {path!r} has {z.size} values; its header says {nr} x {nc}", name
        )
    z = z.reshape(nr, nc)[::-1]  # first row is the northernmost: flip to increasing y
    if "xllcenter" in header:
        x0, y0 = header["xllcenter"], header["yllcenter"]
    elif "xllcorner" in header and "yllcorner" in header:
        x0, y0 = header["xllcorner"] + 0.5 * cs, header["yllcorner"] + 0.5 * cs
    else:
        raise PreprocessError(f"ASCII grid {path!r} lacks xllcorner/yllcorner", name)
    nodata = header.get("nodata_value")
    if nodata is not None and np.any(z == nodata):
        raise PreprocessError(
            f"ASCII grid {path!r} has {np.count_nonzero(z == nodata)} NODATA cells; fill them "
            "first (a bed needs a height everywhere)",
            name,
        )
    return x0 + cs * np.arange(nc), y0 + cs * np.arange(nr), z


def _read_xyz(path: str, name: str):
    try:
        d = np.loadtxt(
            path, comments="#", ndmin=2, delimiter="," if "," in open(path).readline() else None
        )
    except (OSError, ValueError) as err:
        raise PreprocessError(f"cannot read XYZ points {path!r}: {err}", name) from None
    if d.shape[1] != 3:
        raise PreprocessError(f"XYZ file {path!r} has {d.shape[1]} columns, expected 3", name)
    xs, xi = np.unique(d[:, 0], return_inverse=True)
    ys, yi = np.unique(d[:, 1], return_inverse=True)
    if len(xs) * len(ys) != len(d) or len(xs) < 2 or len(ys) < 2:
        raise PreprocessError(
            f"XYZ points in {path!r} are not a regular raster: {len(d)} points on "
            f"{len(xs)} distinct x and {len(ys)} distinct y",
            name,
        )
    z = np.full((len(ys), len(xs)), np.nan)
    z[yi, xi] = d[:, 2]
    if np.any(np.isnan(z)):
        raise PreprocessError(f"XYZ points in {path!r} repeat some (x, y) nodes", name)
    return xs, ys, z


class DEM(Geometry):
    """``DEM(path)`` reads ``.asc`` or ``.xyz``/``.txt``/``.csv``; ``DEM(x=..., y=...,
    z=...)`` takes node coordinates (increasing, evenly spaced) and heights ``z[iy, ix]``.

    Placement: translation, rotation about z and (per-axis) scaling; a DEM is a height
    field, so turns about other axes are refused.
    """

    _anisotropic_ok = True

    def __init__(self, path=None, *, x=None, y=None, z=None, name: str | None = None):
        super().__init__(name or (os.path.basename(os.fspath(path)) if path else None))
        if path is not None:
            path = os.fspath(path)
            if not os.path.exists(path):
                raise PreprocessError(f"DEM file {where_file(path)} does not exist", self.name)
            if path.lower().endswith(".asc"):
                x, y, z = _read_asc(path, self.name)
            else:
                x, y, z = _read_xyz(path, self.name)
        if x is None or y is None or z is None:
            raise PreprocessError("give a file path or x, y and z", self.name)
        x, y, z = (np.asarray(a, dtype=float) for a in (x, y, z))
        if z.shape != (len(y), len(x)) or len(x) < 2 or len(y) < 2:
            raise PreprocessError(f"z must be shaped (len(y), len(x)), got {z.shape}", self.name)
        for a, n in ((x, "x"), (y, "y")):
            d = np.diff(a)
            if np.any(d <= 0) or not np.allclose(d, d[0], rtol=1e-6):
                raise PreprocessError(f"{n} nodes must be increasing and evenly spaced", self.name)
        if not np.all(np.isfinite(z)):
            raise PreprocessError("heights must be finite", self.name)
        self.x, self.y, self.z = x, y, z
        self.dx, self.dy = x[1] - x[0], y[1] - y[0]

    def _check_placement(self):
        A = self._A
        if (
            abs(A[2, 0]) > 1e-12
            or abs(A[2, 1]) > 1e-12
            or abs(A[0, 2]) > 1e-12
            or abs(A[1, 2]) > 1e-12
        ):
            raise PreprocessError("a DEM may only be rotated about the z axis", self.name)

    def height(self, xy: np.ndarray):
        """World bed height and its gradient (dh/dx, dh/dy) at world points ``xy`` (N, 2)."""
        self._check_placement()
        A2 = self._A[:2, :2]
        A2inv = np.linalg.inv(A2)
        q = (xy - self._t[:2]) @ A2inv.T
        fx = np.clip((q[:, 0] - self.x[0]) / self.dx, 0.0, len(self.x) - 1.0)
        fy = np.clip((q[:, 1] - self.y[0]) / self.dy, 0.0, len(self.y) - 1.0)
        i = np.minimum(fx.astype(np.int64), len(self.x) - 2)
        j = np.minimum(fy.astype(np.int64), len(self.y) - 2)
        u, v = fx - i, fy - j
        z00, z10 = self.z[j, i], self.z[j, i + 1]
        z01, z11 = self.z[j + 1, i], self.z[j + 1, i + 1]
        h = (1 - u) * (1 - v) * z00 + u * (1 - v) * z10 + (1 - u) * v * z01 + u * v * z11
        # Beyond the raster the clamped height is constant: zero slope there.
        inx = (q[:, 0] > self.x[0]) & (q[:, 0] < self.x[-1])
        iny = (q[:, 1] > self.y[0]) & (q[:, 1] < self.y[-1])
        gx = np.where(inx, ((z10 - z00) * (1 - v) + (z11 - z01) * v) / self.dx, 0.0)
        gy = np.where(iny, ((z01 - z00) * (1 - u) + (z11 - z10) * u) / self.dy, 0.0)
        szz = self._A[2, 2]
        grad = np.column_stack([gx, gy]) @ A2inv * szz  # chain rule, row vectors
        return szz * h + self._t[2], grad

    def bounds(self, dim):
        self._check_placement()
        c = np.array(
            [
                [self.x[0], self.y[0]],
                [self.x[-1], self.y[0]],
                [self.x[0], self.y[-1]],
                [self.x[-1], self.y[-1]],
            ]
        )
        w = c @ self._A[:2, :2].T + self._t[:2]
        zz = self._A[2, 2] * np.array([self.z.min(), self.z.max()]) + self._t[2]
        # Solid below the bed: unbounded downwards.
        return (np.array([*w.min(axis=0), -np.inf]), np.array([*w.max(axis=0), zz.max()]))

    def max_slope(self) -> float:
        gx = np.abs(np.diff(self.z, axis=1)) / self.dx
        gy = np.abs(np.diff(self.z, axis=0)) / self.dy
        s = self._A[2, 2] / min(np.linalg.svd(self._A[:2, :2], compute_uv=False))
        return float(np.hypot(gx.max(), gy.max()) * s)

    def _check_dim(self, dim):
        if dim != 3:
            raise PreprocessError("DEM is 3D only; use Polygon for a 2D bed profile", self.name)

    def contains(self, points, dim, dp):
        self._check_dim(dim)
        h, _ = self.height(points[:, :2])
        return points[:, 2] < h

    def signed_distance(self, points, dim, dp):
        """Distance along the bed normal to first order: (z - h) / sqrt(1 + |grad h|^2),
        exact for a planar bed and within the curvature error elsewhere."""
        self._check_dim(dim)
        h, g = self.height(points[:, :2])
        return (points[:, 2] - h) / np.sqrt(1.0 + np.einsum("ij,ij->i", g, g))

    def normals(self, points, dim, dp):
        self._check_dim(dim)
        _, g = self.height(points[:, :2])
        n = np.column_stack([-g[:, 0], -g[:, 1], np.ones(len(g))])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def min_feature(self, dim):
        return None
