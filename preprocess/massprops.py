"""Mass properties of a body from its geometry: volume, centre of mass, inertia tensor.

Integrated over the lattice at dp (each site inside carries dp^d of volume), which works
for every geometry with an inside test, meshes and flooded point clouds included. The
error is the lattice's surface discrepancy, O(dp / size) relative; analytic values are
used in the tests to bound it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import PreprocessError
from .lattice import Lattice


@dataclass
class MassProperties:
    volume: float  # m^3 (m^2 in 2D: per metre of depth)
    mass: float  # kg
    center_of_mass: np.ndarray  # m
    inertia: np.ndarray  # 3 x 3, kg m^2, about the centre of mass, world axes


def mass_properties(
    geom,
    dp: float,
    dim: int,
    *,
    density: float | None = None,
    mass: float | None = None,
    center_of_mass=None,
    inertia=None,
    origin=(0.0, 0.0, 0.0),
) -> MassProperties:
    """Mass properties of ``geom``: from ``density`` (kg/m^3) or scaled to a given total
    ``mass`` (kg); ``center_of_mass`` and ``inertia`` (3 x 3 about the centre of mass)
    override the computed ones where the real body's mass is not spread uniformly."""
    if (density is None) == (mass is None):
        raise PreprocessError("give exactly one of density or mass", geom.name)
    b = geom.bounds(dim)
    if b is None or not (np.all(np.isfinite(b[0])) and np.all(np.isfinite(b[1]))):
        raise PreprocessError("a body needs a bounded geometry", geom.name)
    lat = Lattice(dp, dim, origin)
    pts = [p[geom.contains(p, dim, dp)] for p in lat.sites(b[0] - dp, b[1] + dp)]
    p = np.concatenate(pts) if pts else np.zeros((0, 3))
    if len(p) == 0:
        raise PreprocessError("the body holds no lattice site: thinner than dp", geom.name)
    cell = dp**dim
    volume = len(p) * cell
    rho = float(density) if density is not None else float(mass) / volume
    if not rho > 0:
        raise PreprocessError(f"density/mass must be positive, got {density or mass}", geom.name)
    m = rho * volume
    com = p.mean(axis=0) if center_of_mass is None else np.asarray(center_of_mass, float)
    if inertia is None:
        r = p - com
        r2 = np.einsum("ij,ij->i", r, r)
        # I = sum m_i (|r|^2 E - r r^T), plus each cell's own inertia (dp^2/6 per axis pair).
        inertia = rho * cell * (np.eye(3) * r2.sum() - r.T @ r)
        inertia += np.eye(3) * m * dp**2 / 6.0
    else:
        inertia = np.asarray(inertia, dtype=float)
        if inertia.shape != (3, 3):
            raise PreprocessError("inertia must be a 3 x 3 matrix", geom.name)
    return MassProperties(volume, m, com, inertia)
