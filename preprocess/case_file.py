"""case.h5, schema version 1: write, read and validate (docs/formats.md, "case.h5").

The solver (core/src/io/case_reader.cpp) checks the same rules on its side; a change to
the format changes both in the same commit. Every message names the group, dataset or
attribute and what was expected.
"""

from __future__ import annotations

import difflib
import os
import tempfile
from dataclasses import dataclass, field

import h5py
import numpy as np

from .errors import PreprocessError, fmt

SCHEMA = "hydrosph-case"
SCHEMA_VERSION = 1

KERNELS = ("wendland_c2", "cubic_spline")
VISCOSITIES = ("artificial", "laminar", "laminar_sps")
DIFFUSIONS = ("none", "molteni_colagrossi2009", "fourtakas2019")
BOUNDARIES = ("dbc",)
FRICTIONS = ("full", "no_tangential", "no_viscous")
WALL_VELOCITIES = ("zero", "adami2012")
INTEGRATORS = ("predictor_corrector", "symplectic")
RESERVED_GROUPS = ("bodies", "inlets", "outlets", "motions")

# name -> (type, required, units). type: "int", "float", "str", "float3", "int3", "float2".
# "required" is True, False (optional) or the name of the condition documented in
# formats.md ("if artificial", ...), checked in validate_config.
CONFIG_SCHEMA: dict[str, tuple[str, object, str]] = {
    "dimension": ("int", True, ""),
    "dp": ("float", True, "m"),
    "h": ("float", True, "m"),
    "kernel": ("str", True, ""),
    "rho0": ("float", True, "kg/m^3"),
    "c0": ("float", True, "m/s"),
    "gamma": ("float", False, ""),
    "gravity": ("float3", True, "m/s^2"),
    "viscosity": ("str", True, ""),
    "alpha": ("float", "if artificial", ""),
    "nu": ("float", "if laminar", "m^2/s"),
    "sps_smagorinsky": ("float", False, ""),
    "sps_blin": ("float", False, ""),
    "density_diffusion": ("str", True, ""),
    "delta": ("float", "if diffusion", ""),
    "boundary": ("str", True, ""),
    "boundary_friction": ("str", False, ""),
    "wall_velocity": ("str", False, ""),
    "integrator": ("str", True, ""),
    "cfl": ("float", False, ""),
    "dt_force_factor": ("float", False, ""),
    "dt_viscous_factor": ("float", False, ""),
    "dt_fixed": ("float", False, "s"),
    "t_end": ("float", True, "s"),
    "output_interval": ("float", True, "s"),
    "probe_interval": ("float", True, "s"),
    "checkpoint_interval": ("float", False, "s"),
    "domain_min": ("float3", True, "m"),
    "domain_max": ("float3", True, "m"),
    "periodic": ("int3", False, ""),
    "rho_bounds": ("float2", False, "kg/m^3"),
    "max_speed": ("float", False, "m/s"),
    "derivation": ("str", False, ""),
    "lj_strength": ("float", "if LJ walls", "m^2/s^2"),
    "lj_r0": ("float", False, "m"),
    "lj_p1": ("float", False, ""),
    "lj_p2": ("float", False, ""),
}

PARTICLE_UNITS = {
    "position": "m",
    "velocity": "m/s",
    "density": "kg/m^3",
    "mass": "kg",
    "kind": "1",
    "group": "1",
    "normal": "1",
}


def _err(where: str, msg: str) -> PreprocessError:
    return PreprocessError(msg, where)


def _to_str(v) -> str:
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _to_str(v.item())
    return v


def _coerce(name: str, kind: str, value):
    """The attribute as the Python/numpy value it must be, or an error naming it."""
    where = f"/config attribute {name!r}"
    if kind == "str":
        value = _to_str(value)
        if not isinstance(value, str):
            raise _err(where, f"expected a string, got {value!r}")
        return value
    if kind in ("int", "float"):
        a = np.asarray(value)
        if a.shape != () or a.dtype.kind not in "iuf" + ("b" if kind == "int" else ""):
            raise _err(where, f"expected one number, got {value!r}")
        if kind == "int":
            if a.dtype.kind == "f" and float(a) != int(a):
                raise _err(where, f"expected an integer, got {value!r}")
            return int(a)
        if not np.isfinite(a):
            raise _err(where, f"expected a finite number, got {value!r}")
        return float(a)
    n = {"float3": 3, "int3": 3, "float2": 2}[kind]
    a = np.asarray(value)
    if a.shape != (n,) or a.dtype.kind not in "iuf":
        raise _err(where, f"expected {n} numbers, got {value!r}")
    if kind == "int3":
        if np.any(a != np.round(a)):
            raise _err(where, f"expected {n} integers, got {value!r}")
        return a.astype(np.int64)
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise _err(where, f"expected finite numbers, got {value!r}")
    return a


def validate_config(config: dict) -> dict:
    """Check /config against formats.md; return it with values coerced to their types."""
    out = {}
    for name, value in config.items():
        if name not in CONFIG_SCHEMA:
            near = difflib.get_close_matches(name, CONFIG_SCHEMA, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise _err(f"/config attribute {name!r}", f"unknown attribute{hint}")
        out[name] = _coerce(name, CONFIG_SCHEMA[name][0], value)
    for name, (_, required, _) in CONFIG_SCHEMA.items():
        if required is True and name not in out:
            raise _err(f"/config attribute {name!r}", "required attribute is missing")

    def need(name, cond):
        if name not in out:
            raise _err(f"/config attribute {name!r}", f"required when {cond}")

    def choice(name, allowed):
        if out[name] not in allowed:
            raise _err(
                f"/config attribute {name!r}",
                f"expected one of {', '.join(map(repr, allowed))}, got {out[name]!r}",
            )

    def positive(name, strict=True):
        if name in out:
            v = out[name]
            if (v <= 0) if strict else (v < 0):
                raise _err(
                    f"/config attribute {name!r}",
                    f"must be {'> 0' if strict else '>= 0'}, got {v!r}",
                )

    choice("kernel", KERNELS)
    choice("viscosity", VISCOSITIES)
    choice("density_diffusion", DIFFUSIONS)
    choice("boundary", BOUNDARIES)
    choice("integrator", INTEGRATORS)
    if "boundary_friction" in out:
        choice("boundary_friction", FRICTIONS)
    if "wall_velocity" in out:
        choice("wall_velocity", WALL_VELOCITIES)
        if out["wall_velocity"] == "adami2012" and out["viscosity"] == "artificial":
            raise _err(
                "/config attribute 'wall_velocity'",
                "'adami2012' acts on the laminar viscous term: it needs viscosity = 'laminar'"
                " or 'laminar_sps'",
            )
    if out["dimension"] not in (2, 3):
        raise _err("/config attribute 'dimension'", f"must be 2 or 3, got {out['dimension']}")
    if out["viscosity"] == "artificial":
        need("alpha", "viscosity = 'artificial'")
    if out["viscosity"] in ("laminar", "laminar_sps"):
        need("nu", f"viscosity = {out['viscosity']!r}")
    if out["density_diffusion"] != "none":
        need("delta", "density_diffusion is not 'none'")
    for name in (
        "dp",
        "h",
        "rho0",
        "c0",
        "gamma",
        "nu",
        "t_end",
        "probe_interval",
        "cfl",
        "dt_force_factor",
        "dt_viscous_factor",
        "max_speed",
        "lj_strength",
        "lj_p1",
        "lj_p2",
    ):
        positive(name)
    if out.get("lj_p1", 12.0) <= out.get("lj_p2", 4.0):
        raise _err("/config attributes 'lj_p1'/'lj_p2'", "expected lj_p1 > lj_p2")
    for name in (
        "alpha",
        "delta",
        "output_interval",
        "checkpoint_interval",
        "dt_fixed",
        "lj_r0",
        "sps_smagorinsky",
        "sps_blin",
    ):
        positive(name, strict=False)
    lo, hi = out["domain_min"], out["domain_max"]
    if np.any(hi <= lo) if out["dimension"] == 3 else np.any(hi[[0, 2]] <= lo[[0, 2]]):
        raise _err(
            "/config attribute 'domain_max'",
            f"must exceed domain_min on every axis: {fmt(lo)} .. {fmt(hi)}",
        )
    if out["dimension"] == 2 and out["gravity"][1] != 0:
        raise _err("/config attribute 'gravity'", "a 2D case (x-z plane) has no y gravity")
    if "rho_bounds" in out:
        rb = out["rho_bounds"]
        if not (0 < rb[0] < rb[1]):
            raise _err("/config attribute 'rho_bounds'", f"expected 0 < low < high, got {rb}")
    if "periodic" in out:
        per = out["periodic"]
        if np.any((per != 0) & (per != 1)):
            raise _err("/config attribute 'periodic'", f"entries must be 0 or 1, got {per}")
        if out["dimension"] == 2 and per[1]:
            raise _err("/config attribute 'periodic'", "a 2D case cannot be periodic in y")
        for ax in np.nonzero(per)[0]:
            if hi[ax] - lo[ax] < 3 * 2 * out["h"]:
                raise _err(
                    "/config attribute 'periodic'",
                    f"axis {'xyz'[ax]} is periodic but the domain holds fewer than 3 "
                    f"cells of 2h = {2 * out['h']:g} m",
                )
    return out


@dataclass
class Probes:
    """Probe definitions of /probes; empty lists mean that probe type is absent."""

    gauge_names: list[str] = field(default_factory=list)
    gauge_positions: list = field(default_factory=list)  # (x, y, z_min)
    gauge_z_max: list = field(default_factory=list)
    point_names: list[str] = field(default_factory=list)
    point_positions: list = field(default_factory=list)
    force_names: list[str] = field(default_factory=list)
    force_groups: list[int] = field(default_factory=list)
    force_centers: list = field(default_factory=list)

    def is_empty(self) -> bool:
        return not (self.gauge_names or self.point_names or self.force_names)


@dataclass
class Case:
    particles: dict
    config: dict
    probes: Probes
    title: str = ""
    created_by: str = ""
    planes: dict = field(default_factory=dict)  # /planes: name, point, normal (read only)


def _check_planes(planes: dict, cfg: dict) -> None:
    """/planes (formats.md): lj_strength set, unit normals (the solver checks the rest)."""
    if "lj_strength" not in cfg:
        raise _err("/config attribute 'lj_strength'", "required when the case has /planes")
    n = np.asarray(planes["normal"], dtype=float)
    p = np.asarray(planes["point"], dtype=float)
    if n.shape != (len(planes["name"]), 3) or p.shape != n.shape:
        raise _err("/planes", "expected point and normal of shape P x 3 for P names")
    if not np.all(np.isfinite(n)) or np.any(np.abs(np.linalg.norm(n, axis=1) - 1) > 1e-6):
        raise _err("/planes/normal", "expected finite unit vectors (|n| = 1 within 1e-6)")


def _check_names(names, where):
    for n in names:
        if not isinstance(n, str) or not n:
            raise _err(where, f"names must be non-empty strings, got {n!r}")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _err(where, f"names must be unique; repeated: {', '.join(dup)}")


def validate_case(particles: dict, config: dict, probes: Probes | None = None) -> dict:
    """Check particles, /config and /probes together; return the coerced config."""
    cfg = validate_config(config)
    dim = cfg["dimension"]
    lo, hi = cfg["domain_min"], cfg["domain_max"]
    for req in ("position", "velocity", "density", "mass", "kind", "group"):
        if req not in particles:
            raise _err(f"/particles/{req}", "required dataset is missing")
    for name in particles:
        if name not in PARTICLE_UNITS:
            raise _err(f"/particles/{name}", "unknown dataset")
    pos = particles["position"]
    n = len(pos)
    shapes = {
        "position": (n, 3),
        "velocity": (n, 3),
        "normal": (n, 3),
        "density": (n,),
        "mass": (n,),
        "kind": (n,),
        "group": (n,),
    }
    for name, arr in particles.items():
        if tuple(arr.shape) != shapes[name]:
            raise _err(f"/particles/{name}", f"expected shape {shapes[name]}, got {arr.shape}")
    if n == 0:
        raise _err("/particles", "a case needs at least one particle")
    for name in ("position", "velocity", "density", "mass", "normal"):
        if name in particles and not np.all(np.isfinite(particles[name])):
            raise _err(f"/particles/{name}", "values must be finite")
    out = ~np.all((pos >= lo) & (pos <= hi), axis=1)
    if dim == 2:
        out = ~np.all((pos[:, [0, 2]] >= lo[[0, 2]]) & (pos[:, [0, 2]] <= hi[[0, 2]]), axis=1)
    if np.any(out):
        k = np.nonzero(out)[0][0]
        raise _err(
            "/particles/position",
            f"{np.count_nonzero(out)} particle(s) outside the domain "
            f"{fmt(lo)} .. {fmt(hi)}, e.g. row {k} at {fmt(pos[k])}",
        )
    if dim == 2:
        for name in ("position", "velocity", "normal"):
            if name in particles and np.any(particles[name][:, 1] != 0):
                raise _err(f"/particles/{name}", "y components must be 0 in a 2D case")
    for name in ("density", "mass"):
        if np.any(particles[name] <= 0):
            raise _err(f"/particles/{name}", "values must be > 0")
    kind = particles["kind"]
    if np.any((kind != 0) & (kind != 1) & ((kind != 2) | ("lj_strength" not in cfg))):
        raise _err(
            "/particles/kind",
            "values must be 0 (fluid) or 1 (fixed boundary), or 2 (lj boundary) with /config "
            "attribute 'lj_strength' set, in schema version 1",
        )
    if np.any(particles["group"] < 0):
        raise _err("/particles/group", "group ids must be >= 0")
    if probes is not None:
        _check_names(probes.gauge_names, "/probes/gauges/name")
        _check_names(probes.point_names, "/probes/points/name")
        _check_names(probes.force_names, "/probes/forces/name")
        for nm, p, zmax in zip(
            probes.gauge_names, probes.gauge_positions, probes.gauge_z_max, strict=True
        ):
            p = np.asarray(p, dtype=float)
            if not np.all(np.isfinite(p)) or not np.isfinite(zmax) or zmax <= p[2]:
                raise _err(
                    f"gauge {nm!r}",
                    f"needs finite x, y and z_min < z_max; got {fmt(p)}, z_max {zmax}",
                )
            if dim == 2 and p[1] != 0:
                raise _err(f"gauge {nm!r}", "y must be 0 in a 2D case")
        for nm, p in zip(probes.point_names, probes.point_positions, strict=True):
            p = np.asarray(p, dtype=float)
            if not np.all(np.isfinite(p)) or np.any(p < lo) or np.any(p > hi):
                raise _err(
                    f"point probe {nm!r}",
                    f"position {fmt(p)} is not inside the domain {fmt(lo)} .. {fmt(hi)}",
                )
            if dim == 2 and p[1] != 0:
                raise _err(f"point probe {nm!r}", "y must be 0 in a 2D case")
        groups = set(np.unique(particles["group"][kind == 1]).tolist())
        for nm, g, c in zip(
            probes.force_names, probes.force_groups, probes.force_centers, strict=True
        ):
            if int(g) not in groups:
                raise _err(
                    f"force probe {nm!r}",
                    f"group {g} has no boundary particles (boundary groups: {sorted(groups)})",
                )
            if not np.all(np.isfinite(np.asarray(c, dtype=float))):
                raise _err(f"force probe {nm!r}", "center must be finite")
    return cfg


_DTYPES = {
    "position": np.float64,
    "velocity": np.float64,
    "density": np.float64,
    "mass": np.float64,
    "kind": np.uint8,
    "group": np.int32,
    "normal": np.float64,
}


def _write_strings(g, name, values):
    g.create_dataset(name, data=np.array(values, dtype=object), dtype=h5py.string_dtype("utf-8"))


def write_case_file(
    path,
    particles: dict,
    config: dict,
    probes: Probes | None = None,
    *,
    title: str = "",
    created_by: str = "",
) -> None:
    """Validate and write case.h5 atomically: a temporary file in the same folder, renamed
    over ``path`` only when complete; nothing is left behind on error."""
    cfg = validate_case(particles, config, probes)
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".part", dir=folder)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["schema"] = SCHEMA
            f.attrs["schema_version"] = np.int64(SCHEMA_VERSION)
            f.attrs["title"] = title
            if created_by:
                f.attrs["created_by"] = created_by
            gp = f.create_group("particles")
            for name, arr in particles.items():
                ds = gp.create_dataset(name, data=np.asarray(arr, dtype=_DTYPES[name]))
                ds.attrs["units"] = PARTICLE_UNITS[name]
            gc = f.create_group("config")
            for name, value in cfg.items():
                gc.attrs[name] = value
            if probes is not None and not probes.is_empty():
                pr = f.create_group("probes")
                if probes.gauge_names:
                    g = pr.create_group("gauges")
                    _write_strings(g, "name", probes.gauge_names)
                    g.create_dataset(
                        "position", data=np.asarray(probes.gauge_positions, dtype=np.float64)
                    )
                    g.create_dataset("z_max", data=np.asarray(probes.gauge_z_max, dtype=np.float64))
                    g["position"].attrs["units"] = "m"
                    g["z_max"].attrs["units"] = "m"
                if probes.point_names:
                    g = pr.create_group("points")
                    _write_strings(g, "name", probes.point_names)
                    g.create_dataset(
                        "position", data=np.asarray(probes.point_positions, dtype=np.float64)
                    )
                    g["position"].attrs["units"] = "m"
                if probes.force_names:
                    g = pr.create_group("forces")
                    _write_strings(g, "name", probes.force_names)
                    g.create_dataset("group", data=np.asarray(probes.force_groups, dtype=np.int32))
                    g.create_dataset(
                        "center", data=np.asarray(probes.force_centers, dtype=np.float64)
                    )
                    g["center"].attrs["units"] = "m"
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def _strings(ds) -> list[str]:
    return [_to_str(s) for s in ds[()]]


def read_case_file(path) -> Case:
    """Read and validate a case file; every rule of formats.md is checked."""
    path = os.fspath(path)
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise PreprocessError(f"cannot open as HDF5: {err}", path) from None
    with f:
        if _to_str(f.attrs.get("schema")) != SCHEMA:
            raise _err(
                f"{path}: root attribute 'schema'",
                f"expected {SCHEMA!r}, got {f.attrs.get('schema')!r}",
            )
        if int(f.attrs.get("schema_version", -1)) != SCHEMA_VERSION:
            raise _err(
                f"{path}: root attribute 'schema_version'",
                f"expected {SCHEMA_VERSION}, got {f.attrs.get('schema_version')!r}",
            )
        for g in RESERVED_GROUPS:
            if g in f:
                raise _err(f"/{g}", "not supported by schema version 1 yet")
        for req in ("particles", "config"):
            if req not in f:
                raise _err(f"/{req}", "required group is missing")
        particles = {k: f["particles"][k][()] for k in f["particles"]}
        for k, arr in particles.items():
            if k in _DTYPES and arr.dtype != np.dtype(_DTYPES[k]):
                raise _err(
                    f"/particles/{k}", f"expected dtype {np.dtype(_DTYPES[k])}, got {arr.dtype}"
                )
        config = dict(f["config"].attrs)
        planes = {}
        if "planes" in f:
            for req in ("name", "point", "normal"):
                if req not in f["planes"]:
                    raise _err(f"/planes/{req}", "required dataset is missing")
            planes = {
                "name": _strings(f["planes/name"]),
                "point": f["planes/point"][()],
                "normal": f["planes/normal"][()],
            }
        probes = Probes()
        if "probes" in f:
            p = f["probes"]
            if "gauges" in p:
                probes.gauge_names = _strings(p["gauges/name"])
                probes.gauge_positions = list(p["gauges/position"][()])
                probes.gauge_z_max = list(p["gauges/z_max"][()])
            if "points" in p:
                probes.point_names = _strings(p["points/name"])
                probes.point_positions = list(p["points/position"][()])
            if "forces" in p:
                probes.force_names = _strings(p["forces/name"])
                probes.force_groups = [int(g) for g in p["forces/group"][()]]
                probes.force_centers = list(p["forces/center"][()])
        title = _to_str(f.attrs.get("title", ""))
        created_by = _to_str(f.attrs.get("created_by", ""))
    cfg = validate_case(particles, config, probes)
    if planes:
        _check_planes(planes, cfg)
    return Case(particles, cfg, probes, title, created_by, planes)
