"""Closest points on triangles and segments, vectorised over pairs."""

from __future__ import annotations

import numpy as np


def closest_point_on_triangles(p, a, b, c):
    """Closest point to each ``p[i]`` on triangle ``(a[i], b[i], c[i])``; all (M, 3).

    Ericson, *Real-Time Collision Detection* (2005), section 5.1.5: the Voronoi region of
    the point decides between a vertex, an edge and the face. Written with masks so that
    millions of pairs run as a few array operations.
    """
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2

    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        out = a + ab * v[:, None] + ac * w[:, None]
        # Regions from the lowest to the highest priority: later assignments win, so the
        # order reproduces Ericson's early returns.
        m = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out[m] = (b + (c - b) * t[:, None])[m]
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        out[m] = (a + ac * t[:, None])[m]
        m = (d6 >= 0) & (d5 <= d6)
        out[m] = c[m]
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        out[m] = (a + ab * t[:, None])[m]
        m = (d3 >= 0) & (d4 <= d3)
        out[m] = b[m]
        m = (d1 <= 0) & (d2 <= 0)
        out[m] = a[m]
    # A triangle degenerate to a segment leaves NaN only where no region applied; its
    # vertices are then the best available answer.
    bad = ~np.all(np.isfinite(out), axis=1)
    if np.any(bad):
        cand = np.stack([a[bad], b[bad], c[bad]])
        k = np.argmin(np.linalg.norm(cand - p[bad][None], axis=2), axis=0)
        out[bad] = cand[k, np.arange(k.size)]
    return out
