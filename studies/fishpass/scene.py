"""Vertical-slot fish pass (BAW laboratory model), parametrised as in scenes.md.

``build_geometry(p)`` builds what hydrosph.preprocess can build today: the flume (floor,
side and end walls), the cross-walls of baffles A, B and C, the water in the pools, the
gauges A/B of every pool and the ADV grid, all tilted by the slope. ``build_scene(p)``
adds the open boundaries (pseudo-inlet, outlet) and the Lennard-Jones walls, which the
preprocess and the solver do not provide yet: it refuses with a message naming them
(the workflow refuses the study before that, from study.yaml ``requires``).

Flume coordinates before tilting: x downstream (x = 0 at the upstream end of pool 1),
y across from the side wall where the long baffles B start, z normal to the floor.
Interpretation of the baffles (scenes.md gives lengths, not a drawing): each cross-wall
is B (y from 0 to baffle_b_length) and A (y from pool_width - baffle_a_length to
pool_width), both wall_thickness thick along x, leaving the slot (slot_projection wide
across) between them; C is a block baffle_c_length long along x on B's slot end,
shifted baffle_c_offset downstream, which makes the slot oblique. Gauge A sits in the
jet's low-water zone 0.25 m below a slot, gauge B in the recirculation near the next
cross-wall's long baffle; both are our choice (the report gives no positions).
"""

from __future__ import annotations

import math

from hydrosph.preprocess import Box, Scene


def pool_x0(p, i: int) -> float:
    """Upstream end of pool i (1 = upstream) in flume x."""
    return (i - 1) * (p.pool_length + p.wall_thickness)


def _tilt(geom, angle_deg):
    # Rotating about +y by +angle lowers the floor downstream (x up, z down).
    return geom.rotate(angle_deg, axis=(0.0, 1.0, 0.0), center=(0.0, 0.0, 0.0))


def build_geometry(p) -> Scene:
    if p.adv_pool > p.n_pools:
        raise ValueError(f"adv_pool {p.adv_pool} > n_pools {p.n_pools}: no such pool")
    dp, W, Hw, t = p.dp, p.pool_width, p.wall_height, p.wall_thickness
    angle = math.degrees(math.atan(p.slope))
    x_end = pool_x0(p, p.n_pools + 1) - t  # downstream end of the last pool
    x0, x1 = -p.inflow_length, x_end + p.outflow_length
    pad = 4 * dp
    # The domain holds the tilted flume plus the fall into the outlet zone.
    drop = (x1 - x0) * math.sin(math.radians(angle)) + p.outlet_length + p.ramp_height
    scene = Scene(
        dimension=3,
        dp=dp,
        domain=(
            (x0 - pad, -pad, -drop - Hw - pad),
            (x1 + p.outlet_length + pad, W + pad, Hw + pad),
        ),
        title=f"vertical-slot fish pass, {p.n_pools} pools, dp = {dp:g} m",
    )
    flume = _tilt(Box((x0, 0.0, 0.0), (x1, W, Hw), name="flume"), angle)
    scene.boundary(flume, layers=3)
    roof = _tilt(Box((x0 - pad, -pad, Hw), (x1 + pad, W + pad, Hw + pad), name="roof"), angle)
    scene.punch(roof, only="flume")
    ramp = Box((x1 - p.ramp_length, 0.0, 0.0), (x1, W, p.ramp_height), name="ramp")
    scene.boundary(_tilt(ramp, angle), layers=3, direction="inward")
    for i in range(1, p.n_pools):
        xw = pool_x0(p, i + 1) - t
        walls = {
            "B": Box((xw, 0.0, 0.0), (xw + t, p.baffle_b_length, Hw)),
            "A": Box((xw, W - p.baffle_a_length, 0.0), (xw + t, W, Hw)),
            "C": Box(
                (xw + p.baffle_c_offset, p.baffle_b_length - t, 0.0),
                (xw + p.baffle_c_offset + p.baffle_c_length, p.baffle_b_length, Hw),
            ),
        }
        for name, box in walls.items():
            box.name = f"wall{i}{name}"
            # The walls are thinner than dp (29 mm): layers around them, not inside, and
            # the fluid lattice sites they take are unfilled. (The report used one layer
            # of LJ particles at dp/2 spacing; that needs the LJ boundary model.)
            scene.boundary(_tilt(box, angle), layers=2)
            scene.unfill(_tilt(box, angle), distance=2.5 * dp)
    for i in range(1, p.n_pools + 1):
        xa = pool_x0(p, i)
        water = Box((xa, 0.0, 0.0), (xa + p.pool_length, W, p.water_depth), name=f"pool{i}")
        scene.fill(_tilt(water, angle))
        _add_gauges(scene, p, i, angle)
    _add_adv_grid(scene, p, angle)
    return scene


def _world(x, y, z, angle):
    a = math.radians(angle)
    return (x * math.cos(a) + z * math.sin(a), y, -x * math.sin(a) + z * math.cos(a))


def _add_gauges(scene, p, i, angle):
    xa = pool_x0(p, i)
    slot_y = p.baffle_b_length + 0.5 * p.slot_projection
    for name, (x, y) in {
        "A": (xa + 0.25, slot_y),
        "B": (xa + p.pool_length - 0.15, 0.5 * p.baffle_b_length),
    }.items():
        wx, wy, wz = _world(x, y, 0.0, angle)
        scene.gauge(f"pool{i}_{name}", wx, wy, z_min=wz, z_max=wz + p.wall_height)


def _add_adv_grid(scene, p, angle):
    xa = pool_x0(p, p.adv_pool)
    margin = 0.05
    nx, ny = p.adv_nx, p.adv_ny
    for ix in range(nx):
        x = xa + margin + ix * (p.pool_length - 2 * margin - p.baffle_c_length) / max(nx - 1, 1)
        for iy in range(ny):
            y = margin + iy * (p.pool_width - 2 * margin) / max(ny - 1, 1)
            scene.point(f"adv_{ix:02d}_{iy:02d}", _world(x, y, p.adv_height, angle))


def build_scene(p) -> Scene:
    """The runnable case: geometry plus pseudo-inlet, outlet and Lennard-Jones walls.

    hydrosph.preprocess has no API for open boundaries or LJ walls yet (and
    hydrosph-solve v1 rejects /inlets, /outlets, /planes), so this refuses, naming them,
    instead of writing a case with the wrong boundaries."""
    build_geometry(p)  # the part that exists is checked all the same
    raise NotImplementedError(
        "fishpass needs a pseudo-inlet (inlet_zone_dp dp long, imposing the discharge), a "
        "particle-deleting outlet after the ramp and Lennard-Jones side-wall planes and "
        "boundary particles; hydrosph.preprocess has no API for them yet and "
        "hydrosph-solve v1 rejects /inlets, /outlets and /planes"
    )
