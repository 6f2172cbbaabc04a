"""Boundary layers: n layers of particles dp apart, inward or outward of a surface.

Two methods:

- ``lattice``: the lattice sites whose layer distance d to the surface lies in
  ``(0, n dp]`` (outward) or ``[-n dp, 0)`` (inward). The sites are those of the fluid
  lattice, so boundary and fluid particles are never closer than dp; a shape aligned with
  the lattice gets layers exactly at dp/2, 3dp/2, ... from its surface. Works for every
  geometry with a signed distance (primitives, polygons, prisms, meshes, DEMs).
- ``surface``: the layers are copies of a surface sampling shifted along the normals,
  layer k at (k + 1/2) dp from the surface (spheres: Fibonacci spirals) or, for point
  clouds, the points themselves shifted by k dp along their normals (the report's
  ship hull: "three layers dp apart, shrunk along the normals").

Every particle gets the unit normal pointing out of the solid into the fluid side: for
outward layers (solid outside the geometry, e.g. a tank) that is minus the geometry's
outward normal; for inward layers (solid inside, e.g. an obstacle) it is the geometry's
outward normal.
"""

from __future__ import annotations

import numpy as np

from .errors import PreprocessError
from .geometry import PointCloud, Sphere
from .lattice import Lattice


def _region(geom, dim, dp, domain, grow):
    b = geom.bounds(dim)
    dlo, dhi = domain
    if b is None:
        return dlo.copy(), dhi.copy()
    lo, hi = b[0] - grow, b[1] + grow
    # Unbounded directions (a DEM is solid downwards) stop at the domain.
    lo = np.where(np.isfinite(lo), lo, dlo)
    hi = np.where(np.isfinite(hi), hi, dhi)
    return lo, hi


def lattice_layers(
    geom, lattice: Lattice, layers: int, direction: str, domain, chunk: int = 2_000_000
):
    """Positions and normals of lattice-cut layers (see module docstring)."""
    dp, dim = lattice.dp, lattice.dim
    thick = layers * dp
    grow = (layers + 1) * dp if direction == "outward" else dp
    lo, hi = _region(geom, dim, dp, domain, grow)
    if geom.bounds(dim) is None:
        # Unbounded (a plane): only what lies in the domain exists.
        lo, hi = np.maximum(lo, domain[0]), np.minimum(hi, domain[1])
    out_p = []
    tol = 1e-9 * dp  # keeps sites exactly n dp away (shapes aligned with the lattice)
    if geom._exact_sdf:
        if direction == "outward":
            a, b = 0.0, thick + tol

            def keep(d):
                return (d > 0) & (d <= b)
        else:
            a, b = -thick - tol, 0.0

            def keep(d):
                return (d < 0) & (d >= a)

        def value(p):
            return geom.layer_distance(p, dim, dp)

        out_p = list(lattice.select(lo, hi, value, a, b, keep, chunk=chunk))
    if geom._exact_sdf:
        candidates = []
    elif hasattr(geom, "sample_distance"):
        # Meshes: only sites near the surface samples need the exact distance; blocks far
        # from every sample are skipped without touching their sites.
        bound = thick + dp

        def near(p):
            # Queried up to bound plus a block's half-diagonal (Lattice.select, 4 sites a
            # side: < 4 dp), so that a block centre is cut off only when its whole block
            # may be skipped.
            return geom.sample_distance(p, dp, bound + 4 * dp)

        candidates = lattice.select(
            lo, hi, near, -np.inf, bound, lambda v: v <= bound, block=4, chunk=chunk
        )
    else:
        candidates = lattice.sites(lo, hi, chunk)
    for pts in candidates:
        d = geom.layer_distance(pts, dim, dp)
        if direction == "outward":
            keep = (d > 0) & (d <= thick + tol)
        else:
            keep = (d < 0) & (d >= -thick - tol)
        out_p.append(pts[keep])
    pos = np.concatenate(out_p) if out_p else np.zeros((0, 3))
    n = geom.normals(pos, dim, dp) if len(pos) else np.zeros((0, 3))
    if direction == "outward":
        n = -n
    if dim == 2:
        n[:, 1] = 0.0
    return pos, n


def _fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly evenly spread unit vectors (golden-angle spiral, equal-area bands)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5**0.5) * k
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def sphere_layers(geom: Sphere, dp: float, dim: int, layers: int, direction: str):
    """Layers on concentric spheres (circles in 2D) at (k + 1/2) dp from the surface,
    each with about area / dp^(d-1) particles, normals radial."""
    c, R = geom.world_center, geom.world_radius
    sign = 1.0 if direction == "outward" else -1.0
    pos, nrm = [], []
    for k in range(layers):
        r = R + sign * (k + 0.5) * dp
        if r <= 0:
            break
        if dim == 2:
            m = max(1, int(round(2 * np.pi * r / dp)))
            a = 2 * np.pi * (np.arange(m) + 0.5 * (k % 2)) / m
            u = np.column_stack([np.cos(a), np.zeros(m), np.sin(a)])
        else:
            m = max(1, int(round(4 * np.pi * r * r / (dp * dp))))
            u = _fibonacci_sphere(m)
        pos.append(c + r * u)
        # Solid outside the sphere (a spherical cavity): normals point to the centre.
        nrm.append(-u if direction == "outward" else u)
    pos = np.concatenate(pos) if pos else np.zeros((0, 3))
    nrm = np.concatenate(nrm) if nrm else np.zeros((0, 3))
    return pos, nrm


def pointcloud_layers(geom: PointCloud, dp: float, dim: int, layers: int, direction: str):
    """The hull points and ``layers - 1`` copies shifted by k dp along the normals
    (against them for inward layers)."""
    p = geom.world_points
    n = geom.world_normals
    if layers > 1 and n is None:
        raise PreprocessError(
            f"{layers} layers need normals (x y z nx ny nz); this point cloud has none",
            geom.name,
        )
    if n is None:
        n = np.zeros_like(p)
    sign = 1.0 if direction == "outward" else -1.0
    pos = np.concatenate([p + sign * k * dp * n for k in range(layers)])
    # Inward layers: the hull is solid, fluid outside, normals already point there.
    nrm = np.concatenate([n if direction == "inward" else -n] * layers)
    if dim == 2:
        pos[:, 1] = 0.0
        nrm[:, 1] = 0.0
    return pos, nrm


def _box_lj_layer(geom, dp: float, dim: int, direction: str):
    """A Box's Lennard-Jones layer: the surface of the box shrunk (inward) or grown
    (outward) by dp/2, sampled at most dp/2 apart with exact edges and corners. Along an
    axis where the box is thinner than dp the shrunk box collapses to the mid-plane (one
    sheet for a thin wall)."""
    s = geom._scale
    off = 0.5 * dp / s
    lo, hi = geom.lo.astype(float).copy(), geom.hi.astype(float).copy()
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    for ax in axes:
        if direction == "outward":
            lo[ax] -= off
            hi[ax] += off
        elif hi[ax] - lo[ax] <= 2 * off:
            lo[ax] = hi[ax] = 0.5 * (lo[ax] + hi[ax])
        else:
            lo[ax] += off
            hi[ax] -= off
    if dim == 2:
        lo[1] = hi[1] = 0.0
    step = 0.5 * dp / s

    def ticks(ax):
        n = max(1, int(np.ceil((hi[ax] - lo[ax]) / step - 1e-9))) if hi[ax] > lo[ax] else 0
        return lo[ax] + (hi[ax] - lo[ax]) * np.arange(n + 1) / max(n, 1)

    t = {ax: ticks(ax) for ax in (0, 1, 2)}
    parts = []
    for ax in axes:
        others = [b for b in axes if b != ax]
        for side in {lo[ax], hi[ax]}:
            grids = np.meshgrid(*[t[b] for b in others], indexing="ij")
            p = np.empty((grids[0].size, 3))
            p[:, ax] = side
            for b, g in zip(others, grids, strict=True):
                p[:, b] = g.ravel()
            if dim == 2:
                p[:, 1] = 0.0
            parts.append(p)
    local = np.unique(np.concatenate(parts), axis=0)
    pos = local @ geom._A.T + geom._t
    if dim == 2:
        pos[:, 1] = 0.0
    return pos


def lj_layer(geom, dp: float, dim: int, direction: str, lattice_origin, domain):
    """One layer of Lennard-Jones wall particles (kind 2) at spacing dp/2 (twice the
    fluid's linear density, the report's fish pass), dp/2 from the surface on the solid
    side, where the first layer of lattice-cut dynamic boundaries would be: fluid on a
    lattice aligned with the surface then starts exactly dp (the default lj_r0) from it.

    Boxes get the exact shrunk (grown) surface (:func:`_box_lj_layer`); every other
    geometry the sites of the lattice of spacing dp/2 that contains the fluid lattice
    whose layer distance lies in [-3dp/4, -dp/4) (inward) or (dp/4, 3dp/4] (outward)."""
    from .geometry import Box

    if isinstance(geom, PointCloud):
        raise PreprocessError("Lennard-Jones layers of point clouds are not implemented", geom.name)
    if isinstance(geom, Box):
        pos = _box_lj_layer(geom, dp, dim, direction)
    else:
        origin = np.asarray(lattice_origin, dtype=float) - 0.25 * dp
        fine = Lattice(0.5 * dp, dim, origin)
        lo, hi = _region(geom, dim, dp, domain, dp)
        if geom.bounds(dim) is None:
            lo, hi = np.maximum(lo, domain[0]), np.minimum(hi, domain[1])
        a, b = (0.25 * dp, 0.75 * dp) if direction == "outward" else (-0.75 * dp, -0.25 * dp)

        def keep(d):
            return (d > a) & (d <= b) if direction == "outward" else (d >= a) & (d < b)

        out = []
        if geom._exact_sdf:
            out = list(fine.select(lo, hi, lambda p: geom.layer_distance(p, dim, dp), a, b, keep))
        else:
            for pts in fine.sites(lo, hi):
                out.append(pts[keep(geom.layer_distance(pts, dim, dp))])
        pos = np.concatenate(out) if out else np.zeros((0, 3))
    n = geom.normals(pos, dim, dp) if len(pos) else np.zeros((0, 3))
    if direction == "outward":
        n = -n
    if dim == 2:
        n[:, 1] = 0.0
    return pos, n
