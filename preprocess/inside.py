"""Inside tests for closed triangle meshes, robust to the degenerate hits of real files.

``check_watertight`` comes first: parity only means something for a closed surface.
``inside_mesh`` casts a vertical ray (+z) from every query point and counts the triangles
it crosses. Rays from a lattice hit vertices and edges exactly all the time (meshes are
often drawn on the same round numbers as the lattice), so the 2D point-in-triangle test
uses *simulation of simplicity* (Edelsbrunner & Muecke 1990): the query point is moved by
an infinitesimal (eps, eps^2), which puts it in general position. Each edge's value is
computed from its endpoints in one canonical order, so the two triangles sharing an edge
see exactly the same number and the perturbed point lies on exactly one side of it. A
vertex hit is then counted by exactly one triangle of its fan, a silhouette edge by zero
or two, and vertical faces by none.

Vectorised: points are grouped into vertical columns (lattice points share few columns),
columns are binned on a 2D grid, and (triangle, column) candidate pairs are tested in
blocks, so millions of query points take seconds.
"""

from __future__ import annotations

import numpy as np

from .errors import PreprocessError, fmt


def merge_vertices(vertices: np.ndarray, faces: np.ndarray):
    """Merge exactly coincident vertices (STL stores each triangle's own copies) and drop
    faces that collapse to a segment or a point."""
    uniq, inv = np.unique(vertices, axis=0, return_inverse=True)
    f = inv.reshape(-1)[faces]
    ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    return uniq, f[ok]


def check_watertight(vertices: np.ndarray, faces: np.ndarray, name: str) -> None:
    """Raise unless every edge is shared by an even number of faces (two, for a manifold).

    The message gives how many edges are open and where (their bounding box and the first
    few midpoints), so the hole can be found in a mesh viewer."""
    if len(faces) == 0:
        raise PreprocessError("mesh has no triangles", name)
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e.sort(axis=1)
    key = e[:, 0].astype(np.int64) * len(vertices) + e[:, 1]
    uniq, counts = np.unique(key, return_counts=True)
    bad = uniq[counts % 2 == 1]
    if bad.size:
        i, j = bad // len(vertices), bad % len(vertices)
        mid = 0.5 * (vertices[i] + vertices[j])
        lo, hi = mid.min(axis=0), mid.max(axis=0)
        first = "; ".join(f"({m[0]:.4g}, {m[1]:.4g}, {m[2]:.4g})" for m in mid[:3])
        raise PreprocessError(
            f"mesh is not watertight: {bad.size} open edge(s) (used by an odd number of "
            f"triangles) between {fmt(lo)} and {fmt(hi)} m, "
            f"e.g. at {first}; close the holes (e.g. MeshLab 'Close Holes') before use",
            name,
        )


def _canonical_edges(tri2: np.ndarray):
    """Per triangle and directed edge (a->b, b->c, c->a): the edge's endpoints in
    lexicographic order (ux, uy, dx, dy), whether the direction was flipped, and the sign
    the perturbation gives where the edge value is exactly zero."""
    u = tri2
    v = np.roll(tri2, -1, axis=1)
    swap = (u[..., 0] > v[..., 0]) | ((u[..., 0] == v[..., 0]) & (u[..., 1] > v[..., 1]))
    a = np.where(swap[..., None], v, u)
    b = np.where(swap[..., None], u, v)
    d = b - a
    # e(p + (eps, eps^2)) = e - dy*eps + dx*eps^2: where e == 0 the first non-zero term
    # decides; a zero-length edge (vertical in 3D) gives 0 and never contains a point.
    tie = np.sign(-d[..., 1])
    tie = np.where(tie == 0, np.sign(d[..., 0]), tie)
    flip = np.where(swap, -1.0, 1.0)
    return a, d, tie, flip


def _columns(points: np.ndarray):
    # Sorting (x, y) pairs as complex numbers is a lexicographic sort, faster than lexsort.
    xy = np.ascontiguousarray(points[:, :2]).view(np.complex128).ravel()
    order = np.argsort(xy, kind="stable")
    xs, ys = points[order, 0], points[order, 1]
    new = np.ones(len(order), dtype=bool)
    new[1:] = (xs[1:] != xs[:-1]) | (ys[1:] != ys[:-1])
    col_sorted = np.cumsum(new) - 1
    col = np.empty(len(order), dtype=np.int64)
    col[order] = col_sorted
    return col, xs[new], ys[new], order[new]


def _expand(counts: np.ndarray):
    """For rows with ``counts[r]`` items: (row of each item, index of the item in its row)."""
    rows = np.repeat(np.arange(len(counts)), counts)
    starts = np.cumsum(counts) - counts
    return rows, np.arange(rows.size) - starts[rows]


def inside_mesh(
    vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, block: int = 4_000_000
) -> np.ndarray:
    """True where ``points`` (N, 3) lie inside the closed mesh (even-odd rule).

    Points exactly on the surface may go either way. ``block`` bounds the number of
    candidate (triangle, column) pairs held at once."""
    points = np.asarray(points, dtype=float)
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=bool)
    tri = np.asarray(vertices, dtype=float)[faces]  # (T, 3, 3)
    col, cx, cy, first = _columns(points)
    ncol = len(cx)
    ea, ed, etie, eflip = _canonical_edges(tri[:, :, :2])

    # Bin columns on a 2D grid about as fine as the columns are dense.
    x0, x1, y0, y1 = cx.min(), cx.max(), cy.min(), cy.max()
    area = max((x1 - x0) * (y1 - y0), 1e-300)
    h = max(np.sqrt(area / ncol) * 2.0, 1e-12 * max(abs(x0), abs(x1), abs(y0), abs(y1), 1.0))
    nx = int((x1 - x0) / h) + 1
    ny = int((y1 - y0) / h) + 1
    cell_of_col = ((cx - x0) / h).astype(np.int64) * ny + ((cy - y0) / h).astype(np.int64)
    col_by_cell = np.argsort(cell_of_col, kind="stable")
    cell_count = np.bincount(cell_of_col, minlength=nx * ny)
    cell_start = np.cumsum(cell_count) - cell_count

    tx, ty = tri[:, :, 0], tri[:, :, 1]
    ix0 = np.floor((tx.min(axis=1) - x0) / h).astype(np.int64)
    ix1 = np.floor((tx.max(axis=1) - x0) / h).astype(np.int64)
    iy0 = np.floor((ty.min(axis=1) - y0) / h).astype(np.int64)
    iy1 = np.floor((ty.max(axis=1) - y0) / h).astype(np.int64)
    keep = (ix1 >= 0) & (ix0 < nx) & (iy1 >= 0) & (iy0 < ny)
    ix0, ix1 = np.clip(ix0, 0, nx - 1), np.clip(ix1, 0, nx - 1)
    iy0, iy1 = np.clip(iy0, 0, ny - 1), np.clip(iy1, 0, ny - 1)
    tids = np.nonzero(keep)[0]
    wx = ix1[tids] - ix0[tids] + 1
    wy = iy1[tids] - iy0[tids] + 1
    ncell = wx * wy
    # Pairs each triangle will produce, to cut the triangles into blocks of bounded size.
    tri_cells_est = ncell * np.maximum(1, ncol // max(1, np.count_nonzero(cell_count)))

    hit_col, hit_z = [], []
    cum = np.cumsum(tri_cells_est)
    start = 0
    while start < len(tids):
        base = cum[start] - tri_cells_est[start]
        stop = max(int(np.searchsorted(cum, base + block, side="right")), start + 1)
        sl = slice(start, stop)
        start = stop
        t_rows, k = _expand(ncell[sl])
        t = tids[sl][t_rows]
        wyt = wy[sl][t_rows]
        cell = (ix0[t] + k // wyt) * ny + (iy0[t] + k % wyt)
        c_rows, m = _expand(cell_count[cell])
        t = t[c_rows]
        c = col_by_cell[cell_start[cell[c_rows]] + m]
        px, py = cx[c], cy[c]
        sg, ev = [], []
        for k in range(3):
            ax, ay = ea[t, k, 0], ea[t, k, 1]
            e = ed[t, k, 0] * (py - ay) - ed[t, k, 1] * (px - ax)
            sg.append(np.where(e == 0, etie[t, k], np.sign(e)) * eflip[t, k])
            ev.append(e * eflip[t, k])  # the directed edge's value
        inside = (sg[0] == sg[1]) & (sg[1] == sg[2]) & (sg[0] != 0)
        if not np.any(inside):
            continue
        t, c = t[inside], c[inside]
        # Barycentric weights: the value of the edge opposite each vertex.
        wa, wb, wc = ev[1][inside], ev[2][inside], ev[0][inside]
        wsum = wa + wb + wc
        with np.errstate(divide="ignore", invalid="ignore"):
            z = (wa * tri[t, 0, 2] + wb * tri[t, 1, 2] + wc * tri[t, 2, 2]) / wsum
        # wsum == 0 only if the perturbation alone put the point inside: it then sits on
        # the triangle's boundary, where the nearest vertex height is the plane's height.
        z = np.where(np.isfinite(z), z, tri[t, 0, 2])
        hit_col.append(c)
        hit_z.append(z)

    if not hit_col:
        return np.zeros(n, dtype=bool)
    hc = np.concatenate(hit_col)
    hz = np.concatenate(hit_z)
    per_col_pts = np.bincount(col, minlength=ncol)
    out = np.zeros(n, dtype=bool)
    # Columns holding one point (scattered queries): count its hits above it directly.
    single = per_col_pts[hc] == 1
    above = np.bincount(
        hc[single], weights=hz[single] > points[first[hc[single]], 2], minlength=ncol
    )
    one = per_col_pts == 1
    out[first[one]] = (above[one].astype(np.int64) % 2) == 1
    # Columns of many points (lattices): sort hits and points together by (column, z),
    # hits first at equal z so that a hit level with a point counts as below it, and
    # count the hits of the column above each point.
    many_pts = np.nonzero(per_col_pts[col] > 1)[0]
    if len(many_pts):
        hc, hz = hc[~single], hz[~single]
        pc = col[many_pts]
        ev_col = np.concatenate([hc, pc])
        ev_z = np.concatenate([hz, points[many_pts, 2]])
        ev_tag = np.concatenate([np.zeros(hc.size, np.int8), np.ones(len(pc), np.int8)])
        order = np.lexsort((ev_tag, ev_z, ev_col))
        is_hit = ev_tag[order] == 0
        cum_hits = np.cumsum(is_hit)
        per_col = np.bincount(hc, minlength=ncol)
        before_col = np.cumsum(per_col) - per_col
        pos = np.nonzero(~is_hit)[0]
        k = order[pos] - hc.size
        below = cum_hits[pos] - before_col[pc[k]]
        out[many_pts[k]] = ((per_col[pc[k]] - below) % 2) == 1
    return out
