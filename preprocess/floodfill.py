"""The report's flood-fill for a closed point-cloud hull.

Every hull point blocks the voxels whose centres lie within dp of it (a sphere of dp
around each point); a face-connected flood from an interior seed then marks the inside
until the hull stops it. Voxels are the lattice cells ``[i dp, (i+1) dp)`` from the
lattice origin, so their centres are the lattice sites. A flood that reaches the edge of
the hull's bounding grid has leaked through a gap in the hull, which is an error.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .errors import PreprocessError, fmt


class FloodGrid:
    """Result of a flood: a boolean voxel grid ``interior`` and ``wall`` and the index of
    voxel (0, 0, 0)."""

    def __init__(self, hull: np.ndarray, dp: float, dim: int, seed, origin, name: str):
        self.dp, self.dim, self.origin = float(dp), int(dim), np.asarray(origin, dtype=float)
        axes = [0, 2] if dim == 2 else [0, 1, 2]
        self.axes = axes
        h = hull[:, axes]
        o = self.origin[axes]
        cell = np.floor((h - o) / dp).astype(np.int64)
        # Two empty voxels around the hull let the outside be told from a leak.
        self.i0 = cell.min(axis=0) - 2
        shape = tuple(cell.max(axis=0) - self.i0 + 3)
        wall = np.zeros(shape, dtype=bool)
        offs = np.stack(np.meshgrid(*([np.arange(-1, 2)] * len(axes)), indexing="ij"), -1).reshape(
            -1, len(axes)
        )
        # A voxel centre within dp of a hull point lies in the point's cell or a neighbour.
        for off in offs:
            c = cell + off
            centre = o + (c + 0.5) * dp
            near = np.einsum("ij,ij->i", centre - h, centre - h) <= dp * dp * (1 + 1e-12)
            idx = c[near] - self.i0
            wall[tuple(idx.T)] = True
        self.wall = wall

        seed = np.asarray(seed, dtype=float).reshape(-1)
        if seed.shape != (3,):
            raise PreprocessError(f"seed must be (x, y, z), got {seed!r}", name)
        s = np.floor((seed[axes] - o) / dp).astype(np.int64) - self.i0
        if np.any(s < 0) or np.any(s >= shape):
            raise PreprocessError(f"flood seed {fmt(seed)} lies outside the hull", name)
        if wall[tuple(s)]:
            raise PreprocessError(
                f"flood seed {fmt(seed)} lies within dp of the hull; move it inside", name
            )
        structure = ndimage.generate_binary_structure(len(axes), 1)  # faces only
        labels, _ = ndimage.label(~wall, structure=structure)
        region = labels == labels[tuple(s)]
        edge = np.zeros_like(region)
        for ax in range(len(axes)):
            sl0 = [slice(None)] * len(axes)
            sl0[ax] = 0
            sl1 = [slice(None)] * len(axes)
            sl1[ax] = -1
            edge[tuple(sl0)] = True
            edge[tuple(sl1)] = True
        if np.any(region & edge):
            raise PreprocessError(
                f"the flood from seed {fmt(seed)} leaked out of the hull: its "
                f"points leave a gap wider than about 2 dp ({2 * dp:g} m) somewhere; sample "
                "the hull more densely or use a larger dp",
                name,
            )
        self.interior = region

    def _lookup(self, grid: np.ndarray, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float)[:, self.axes]
        c = np.floor((p - self.origin[self.axes]) / self.dp).astype(np.int64) - self.i0
        ok = np.all((c >= 0) & (c < np.array(grid.shape)), axis=1)
        out = np.zeros(len(p), dtype=bool)
        out[ok] = grid[tuple(c[ok].T)]
        return out

    def inside(self, points):
        return self._lookup(self.interior, points)

    def near_hull(self, points):
        return self._lookup(self.wall, points)
