"""Closed triangle meshes read with meshio (STL, OBJ, PLY, VTK/VTU, ...)."""

from __future__ import annotations

import os

import numpy as np
from scipy.spatial import cKDTree

from ..distance import closest_point_on_triangles
from ..errors import PreprocessError, where_file
from ..inside import check_watertight, inside_mesh, merge_vertices
from .base import Geometry


def _triangles_from_meshio(m, name: str) -> tuple[np.ndarray, np.ndarray]:
    faces = []
    for block in m.cells:
        if block.type == "triangle":
            faces.append(block.data)
        elif block.type == "quad":
            q = block.data
            faces.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
        elif block.type == "polygon" or block.type.startswith("polygon"):
            p = block.data
            k = p.shape[1]
            faces.extend(p[:, [0, i, i + 1]] for i in range(1, k - 1))
    if not faces:
        kinds = sorted({b.type for b in m.cells}) or ["none"]
        raise PreprocessError(
            f"mesh has no surface cells (triangles, quads or polygons); found {kinds}", name
        )
    return np.asarray(m.points, dtype=float)[:, :3], np.concatenate(faces).astype(np.int64)


class Mesh(Geometry):
    """A closed surface mesh. ``Mesh(path)`` reads a file with meshio; ``Mesh(vertices=...,
    faces=...)`` takes arrays. Coincident vertices are merged (STL stores each triangle's
    own copies), then watertightness is checked: every edge must be shared by an even
    number of triangles, otherwise the error says how many edges are open and where.

    The inside test is ray parity with simulation of simplicity (``inside.py``); distances
    are exact distances to the nearest triangles found through surface samples.
    Anisotropic scaling is allowed (it is applied to the vertices).
    """

    _anisotropic_ok = True

    def __init__(
        self,
        path: str | os.PathLike | None = None,
        *,
        vertices=None,
        faces=None,
        name: str | None = None,
    ):
        super().__init__(name or (os.path.basename(os.fspath(path)) if path else None))
        if path is not None:
            import meshio

            path = os.fspath(path)
            self.path = path
            if not os.path.exists(path):
                raise PreprocessError(f"mesh file {where_file(path)} does not exist", self.name)
            try:
                m = meshio.read(path)
            except Exception as err:  # meshio raises many types; the message is what counts
                raise PreprocessError(f"cannot read mesh file {path!r}: {err}", self.name) from None
            v, f = _triangles_from_meshio(m, self.name)
        else:
            self.path = None
            if vertices is None or faces is None:
                raise PreprocessError("give a file path or both vertices and faces", self.name)
            v = np.asarray(vertices, dtype=float)
            f = np.asarray(faces, dtype=np.int64)
            if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
                raise PreprocessError("vertices must be (V, 3) and faces (F, 3)", self.name)
            if f.size and (f.min() < 0 or f.max() >= len(v)):
                raise PreprocessError("faces refer to vertices that do not exist", self.name)
        if not np.all(np.isfinite(v)):
            raise PreprocessError("mesh has non-finite vertex coordinates", self.name)
        v, f = merge_vertices(v, f)
        check_watertight(v, f, self.name)
        self.vertices, self.faces = v, f

    # ---------------------------------------------------------------- world data
    @property
    def world_vertices(self) -> np.ndarray:
        w = self._cache.get("wv")
        if w is None:
            w = self._cache["wv"] = self.vertices @ self._A.T + self._t
        return w

    def bounds(self, dim):
        w = self.world_vertices
        return w.min(axis=0), w.max(axis=0)

    def _check_dim(self, dim):
        if dim != 3:
            raise PreprocessError("Mesh is 3D only; use Polygon in a 2D scene", self.name)

    def _samples(self, spacing: float):
        """Points on every triangle at most ``spacing`` apart, with their triangle ids, for
        finding candidate triangles near a query point."""
        key = ("samples", spacing)
        if key in self._cache:
            return self._cache[key]
        tri = self.world_vertices[self.faces]
        edge = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
        nsub = np.maximum(1, np.ceil(edge / spacing).astype(np.int64))
        pts, ids = [tri.mean(axis=1)], [np.arange(len(tri))]
        for n in np.unique(nsub):
            sel = np.nonzero(nsub == n)[0]
            i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
            ok = i + j <= n
            u, v = i[ok] / n, j[ok] / n
            w = 1 - u - v
            p = (
                w[None, :, None] * tri[sel, 0][:, None]
                + u[None, :, None] * tri[sel, 1][:, None]
                + v[None, :, None] * tri[sel, 2][:, None]
            )
            pts.append(p.reshape(-1, 3))
            ids.append(np.repeat(sel, ok.sum()))
        pts, ids = np.concatenate(pts), np.concatenate(ids)
        tree = cKDTree(pts)
        self._cache[key] = (tree, ids)
        return tree, ids

    def surface_samples(self, dp: float, dim: int) -> np.ndarray:
        """Points covering the surface at most dp/2 apart (world coordinates)."""
        return self._samples(0.5 * dp)[0].data

    def closest(self, points: np.ndarray, dp: float, k: int = 8):
        """Unsigned distance, closest surface point and triangle id for each point.

        Candidates are the triangles of the ``k`` nearest surface samples (spacing dp/2);
        the exact closest point on each candidate is computed and the best kept. The
        error against the exact distance is at most the sample spacing and in practice
        far less, which is ample for cutting layers dp thick."""
        points = np.asarray(points, dtype=float)
        tree, ids = self._samples(0.5 * dp)
        k = min(k, tree.n)
        _, nn = tree.query(points, k=k, workers=-1)
        nn = nn.reshape(len(points), k)
        tri = self.world_vertices[self.faces]
        best_d = np.full(len(points), np.inf)
        best_p = np.zeros_like(points)
        best_t = np.zeros(len(points), dtype=np.int64)
        for j in range(k):
            t = ids[nn[:, j]]
            cp = closest_point_on_triangles(points, tri[t, 0], tri[t, 1], tri[t, 2])
            d = np.linalg.norm(points - cp, axis=1)
            better = d < best_d
            best_d[better], best_p[better], best_t[better] = d[better], cp[better], t[better]
        return best_d, best_p, best_t

    # ---------------------------------------------------------------- queries
    def contains(self, points, dim, dp):
        self._check_dim(dim)
        return inside_mesh(self.world_vertices, self.faces, points)

    def signed_distance(self, points, dim, dp):
        self._check_dim(dim)
        d, _, _ = self.closest(points, dp)
        return np.where(self.contains(points, dim, dp), -d, d)

    def sample_distance(self, points, dp, bound=np.inf):
        """Distance to the nearest surface sample (spacing dp): an upper bound of the
        distance to the surface, exceeding it by at most the samples' covering radius
        (dp / sqrt(3) on a triangle's grid), and 1-Lipschitz (a distance to a point set),
        so ``Lattice.select`` can skip blocks with it. Beyond ``bound`` the value is inf."""
        tree, _ = self._samples(dp)
        d, _ = tree.query(points, k=1, distance_upper_bound=bound, workers=-1)
        return d

    def normals(self, points, dim, dp):
        self._check_dim(dim)
        d, cp, t = self.closest(points, dp)
        inside = self.contains(points, dim, dp)
        n = points - cp
        ok = d > 1e-9 * dp
        n[ok] /= d[ok, None]
        n[inside] *= -1.0
        if np.any(~ok):
            # On the surface itself there is no side to point away from: take the face
            # normal in the file's winding order (outward for a consistently wound mesh).
            tri = self.world_vertices[self.faces[t[~ok]]]
            fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            n[~ok] = fn / np.linalg.norm(fn, axis=1, keepdims=True)
        return n

    def volume(self, dim):
        """Enclosed volume by the divergence theorem (independent of face orientation
        only for consistently oriented meshes; the absolute value is returned)."""
        tri = self.world_vertices[self.faces]
        return float(
            abs(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()) / 6.0
        )

    def min_feature(self, dim):
        lo, hi = self.bounds(3)
        return float(np.min(hi - lo))
