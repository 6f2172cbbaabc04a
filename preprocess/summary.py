"""What a build produced: particles per role and object, feature sizes, memory estimate."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

#: Solver device memory per particle (bytes), as the solver itself estimates it
#: (core/src/solver/grid_setup.h, ``kDeviceBytesPerParticle`` + the radix-sort workspace):
#: position and its sort spare (2 x 24 B; the spare also holds the predicted velocity and
#: the time-step terms), three float4 arrays (velocity-density, cell-position,
#: acceleration; 48 B), mass + spare 8, kind + spare 2, group, id, int spare 12, sort keys
#: and permutation with spares 16, sort workspace 8. Optional models add their arrays
#: (solver_common.cpp ``estimate_device_bytes``): the solver's ``--check`` is the reference.
BYTES_PER_PARTICLE = 2 * 24 + 3 * 16 + 8 + 2 + 12 + 16 + 8
#: Cell start table of the uniform grid (cells of size 2h), one uint32 per cell.
BYTES_PER_CELL = 4
#: One probe sample (a point probe, or one dp/2 step of a gauge line).
BYTES_PER_PROBE_SAMPLE = 48
#: Fixed allowance of the solver's estimate (reductions, flags, small buffers).
BYTES_FIXED = 16 << 20


@dataclass
class ObjectCount:
    operation: str  # "fill" or "boundary"
    name: str
    geometry: str
    group: int
    particles: int
    min_feature_particles: float | None


@dataclass
class Summary:
    dimension: int
    dp: float
    domain_min: tuple
    domain_max: tuple
    fluid: int
    boundary: int
    groups: dict
    objects: list[ObjectCount] = field(default_factory=list)
    min_feature_particles: float | None = None
    min_feature_object: str | None = None
    estimated_gpu_bytes: int = 0
    build_seconds: float = 0.0
    probes: dict = field(default_factory=dict)
    declared_unsupported: list[str] = field(default_factory=list)
    lj_boundary: int = 0  # kind-2 Lennard-Jones wall particles
    planes: list[str] = field(default_factory=list)
    inlets: list[str] = field(default_factory=list)
    outlets: list[str] = field(default_factory=list)
    #: Particles the solver allocates (the memory estimate's count): /config capacity if
    #: given, else the solver's derivation from the inflow, else the initial count.
    capacity: int = 0
    capacity_note: str = ""

    @property
    def total(self) -> int:
        return self.fluid + self.boundary + self.lj_boundary

    def to_dict(self) -> dict:
        d = asdict(self)
        d["total"] = self.total
        return d

    def __str__(self) -> str:
        lines = [
            f"scene {self.dimension}D, dp = {self.dp:g} m, domain "
            f"{tuple(float(v) for v in self.domain_min)} .. "
            f"{tuple(float(v) for v in self.domain_max)} m",
            f"particles: {self.total:,} = fluid {self.fluid:,} + boundary {self.boundary:,}"
            + (f" + LJ wall {self.lj_boundary:,}" if self.lj_boundary else ""),
        ]
        for g, n in sorted(self.groups.items()):
            lines.append(f"  boundary group {g}: {n:,}")
        for o in self.objects:
            mf = (
                ""
                if o.min_feature_particles is None
                else f", smallest feature {o.min_feature_particles:.1f} dp"
            )
            grp = f" (group {o.group})" if o.operation == "boundary" else ""
            lines.append(f"  {o.operation} {o.name} [{o.geometry}]{grp}: {o.particles:,}{mf}")
        if self.min_feature_particles is not None:
            lines.append(
                f"smallest feature: {self.min_feature_particles:.1f} particles "
                f"({self.min_feature_object})"
            )
        for kind, names in self.probes.items():
            if names:
                lines.append(f"{kind}: {', '.join(names)}")
        for kind, names in (("LJ planes", self.planes), ("inlets", self.inlets)):
            if names:
                lines.append(f"{kind}: {', '.join(names)}")
        if self.outlets:
            lines.append(f"outlets: {', '.join(self.outlets)}")
        if self.declared_unsupported:
            lines.append("not writable to a schema-1 case: " + ", ".join(self.declared_unsupported))
        cap = ""
        if self.capacity and self.capacity != self.total:
            cap = f" for a capacity of {self.capacity:,} particles ({self.capacity_note})"
        lines.append(
            f"estimated GPU memory: {self.estimated_gpu_bytes / 2**30:.2f} GiB "
            f"({BYTES_PER_PARTICLE} B/particle, the solver's estimate){cap}"
        )
        lines.append(f"built in {self.build_seconds:.1f} s")
        return "\n".join(lines)


def estimate_gpu_bytes(
    n_particles: int, domain_min, domain_max, h: float, dim: int, probe_samples: int = 0
) -> int:
    """The solver's device-memory estimate for a case (same formula as
    ``estimate_bytes`` in core/src/solver/grid_setup.h); the measured figure is the
    ``peak_device_bytes`` of results.h5."""
    ext = np.asarray(domain_max, dtype=float) - np.asarray(domain_min, dtype=float)
    axes = [0, 2] if dim == 2 else [0, 1, 2]
    cells = int(np.prod(np.maximum(1, np.ceil(ext[axes] / (2.0 * h)))))  # cells of 2h
    return int(
        n_particles * BYTES_PER_PARTICLE
        + (cells + 1) * BYTES_PER_CELL
        + probe_samples * BYTES_PER_PROBE_SAMPLE
        + BYTES_FIXED
    )


def quicklook(
    path, positions, kind, group=None, *, max_points: int = 1_000_000, title: str = ""
) -> None:
    """A PNG of the particles (fluid blue, walls faint grey, boundary groups other than 0,
    the force-probe bodies, orange), rendered off-screen with pyvista; large scenes are
    thinned evenly to ``max_points``."""
    import pyvista as pv

    step = max(1, len(positions) // max_points)
    pos, kd = positions[::step], kind[::step].copy()
    if group is not None:
        kd[(kd == 1) & (group[::step] > 0)] = 2
    p = pv.Plotter(off_screen=True, window_size=(1200, 800))
    # Walls faint, water solid: the fluid is what one checks first.
    if np.any(kd == 1):
        p.add_points(
            np.ascontiguousarray(pos[kd == 1]), color="#9a9a9a", opacity=0.08, point_size=2
        )
    if np.any(kd == 2):
        p.add_points(np.ascontiguousarray(pos[kd == 2]), color="#ff7f0e", point_size=3)
    if np.any(kd == 0):
        p.add_points(np.ascontiguousarray(pos[kd == 0]), color="#1f77b4", point_size=3)
    if title:
        p.add_text(title, font_size=10)
    if np.ptp(positions[:, 1]) == 0:
        p.view_xz()
    else:
        p.view_isometric()
    p.screenshot(str(path))
    p.close()
