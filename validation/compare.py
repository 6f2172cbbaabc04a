"""A run against the laboratory: the ``lab_spec`` of a study, the simulated and measured
series it names, and ``compute_run_metrics`` (-> ``metrics.json``).

A ``lab_spec`` is plain data (it comes from study.yaml)::

    {"comparisons": [
        {"name": "P1",
         "sim": {"quantity": "pressure", "probe": "P1"},
         "lab": {"dataset": "spheric2", "variable": "pressure", "select": {"sensor": "P1"}}},
        {"name": "sensor2",
         "sim": {"quantity": "pressure", "probe": "S2"},
         "lab": {"dataset": "lobovsky2014_sensor2", "variable": "pressure",
                 "band": ["pressure_lower", "pressure_upper"]},
         "window": [0.3, 1.2]},
        {"name": "front",
         "sim": {"quantity": "front", "origin": 0.0, "column_width": 0.146},
         "lab": {"dataset": "koshizuka_oka1996", "args": {"source": "pysph"}}}]}

``sim.quantity``: ``level`` / ``depth`` (gauges; ``bed`` m, default the gauge's lower
end), ``pressure`` / ``velocity`` (points), ``force`` / ``torque`` (bodies), with
``component`` x, y, z or ``magnitude`` for vectors (default x); ``front`` (frames; needs
results.h5): compared non-dimensionally, Z = front / L against T = t sqrt(2 g / L), L =
``column_width``. Optional ``sim.scale`` and ``sim.time_shift`` (s, added to simulated
time), ``window`` [t0, t1] (s) and ``peak_mode`` (max, min, abs) per comparison.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from hydrosph.postprocess.derived import front_position, gauge_depth
from hydrosph.postprocess.probes_nc import open_probes
from hydrosph.postprocess.results import Results, open_results

from . import datasets
from .metrics import compare_series, front_error

METRICS_SCHEMA = "hydrosph-metrics"
METRICS_SCHEMA_VERSION = 1

# quantity -> (probe group, variable, name dimension)
QUANTITIES = {
    "level": ("gauges", "level", "gauge"),
    "depth": ("gauges", "level", "gauge"),
    "pressure": ("points", "pressure", "point"),
    "velocity": ("points", "velocity", "point"),
    "force": ("forces", "force", "body"),
    "torque": ("forces", "torque", "body"),
    "front": ("frames", None, None),
}
_SIM_KEYS = {
    "quantity", "probe", "component", "bed", "scale", "time_shift",
    "origin", "column_width", "min_neighbours", "radius", "axis",
}  # fmt: skip
_LAB_KEYS = {"dataset", "args", "variable", "select", "band"}
_CMP_KEYS = {"name", "sim", "lab", "window", "peak_mode"}


class LabSpecError(ValueError):
    """A lab_spec, a probe or a lab variable that does not fit; the message names it."""


def check_lab_spec(lab_spec: dict) -> list[dict]:
    """The comparisons of ``lab_spec``, after checking their keys and quantities."""
    comps = lab_spec.get("comparisons") if isinstance(lab_spec, dict) else None
    if not comps:
        raise LabSpecError("lab_spec needs a non-empty list 'comparisons'")
    seen = set()
    for i, c in enumerate(comps):
        where = f"lab_spec comparison {i} ({c.get('name', '?')})"
        for keys, d, label in (
            (_CMP_KEYS, c, ""),
            (_SIM_KEYS, c.get("sim", {}), "sim."),
            (_LAB_KEYS, c.get("lab", {}), "lab."),
        ):
            unknown = sorted(set(d) - keys)
            if unknown:
                raise LabSpecError(f"{where}: unknown keys {[label + k for k in unknown]}")
        for k in ("name", "sim", "lab"):
            if k not in c:
                raise LabSpecError(f"{where}: missing '{k}'")
        if c["name"] in seen:
            raise LabSpecError(f"{where}: duplicate name {c['name']!r}")
        seen.add(c["name"])
        q = c["sim"].get("quantity")
        if q not in QUANTITIES:
            raise LabSpecError(f"{where}: sim.quantity {q!r} not one of {sorted(QUANTITIES)}")
        if q != "front" and "probe" not in c["sim"]:
            raise LabSpecError(f"{where}: sim.probe is required for quantity {q!r}")
        if q == "front" and "column_width" not in c["sim"]:
            raise LabSpecError(f"{where}: sim.column_width (m) is required for 'front'")
        if "dataset" not in c["lab"]:
            raise LabSpecError(f"{where}: lab.dataset is required")
    return comps


def open_source(path: str | os.PathLike) -> Results | xr.Dataset:
    """results.h5 (lazy :class:`Results`) or probes.nc (a Dataset), by suffix."""
    path = Path(path)
    if path.suffix == ".nc":
        if not path.exists():
            raise FileNotFoundError(f"{path}: probes file does not exist")
        ds = open_probes(path)
        ds.attrs["source_file"] = str(path)
        return ds
    return open_results(path)


def _source_name(source: Results | xr.Dataset) -> str:
    if isinstance(source, Results):
        return str(source.path)
    return str(source.attrs.get("source_file", "probes.nc"))


def simulated_series(source: Results | xr.Dataset, sim: dict) -> xr.DataArray:
    """The simulated series a comparison's ``sim`` names, with ``time`` in s (or the
    non-dimensional T for fronts)."""
    q = sim["quantity"]
    group, var, dim = QUANTITIES[q]
    if q == "front":
        if not isinstance(source, Results):
            raise LabSpecError(
                f"{_source_name(source)}: the front needs the frames of results.h5, not probes.nc"
            )
        kw = {k: sim[k] for k in ("origin", "radius", "min_neighbours", "axis") if k in sim}
        f = front_position(source, **kw)
        L = float(sim["column_width"])
        g = datasets.G
        t = f["time"].values * np.sqrt(2 * g / L)
        if "time_shift" in sim:
            t = t + float(sim["time_shift"]) * np.sqrt(2 * g / L)
        out = xr.DataArray(
            f.values / L * float(sim.get("scale", 1.0)),
            dims="time",
            coords={"time": ("time", t, {"units": "1", "long_name": "T = t sqrt(2g/L)"})},
            attrs={"units": "1", "long_name": "front Z = z/L", "method": f.attrs["method"]},
        )
        return out
    if isinstance(source, Results):
        if not source.has(group):
            raise LabSpecError(f"{source.path}: no {group} recorded, needed for {q!r}")
        ds = getattr(source, group)()
    else:
        if var not in source:
            raise LabSpecError(f"{_source_name(source)}: no {group} ({var}) in probes.nc")
        ds = source
    names = [str(n) for n in ds[dim].values]
    probe = sim["probe"]
    if probe not in names:
        raise LabSpecError(f"{_source_name(source)}: probe {probe!r} not among the {group} {names}")
    if q == "depth":
        da = gauge_depth(ds, sim.get("bed")).sel(gauge=probe)
    else:
        da = ds[var].sel({dim: probe})
    if "component" in da.dims:
        comp = sim.get("component", "x")
        if comp == "magnitude":
            da = np.sqrt((da**2).sum("component")).assign_attrs(da.attrs)
        elif comp in ("x", "y", "z"):
            da = da.sel(component=comp)
        else:
            raise LabSpecError(f"component must be x, y, z or magnitude, not {comp!r}")
    if q == "pressure":
        # A dry point probe (NaN: no fluid within the kernel support) is a sensor out of the
        # water: it reads 0 Pa gauge (the solver's pressure is gauge pressure, P = 0 at rho0).
        dry = int(da.isnull().sum())
        da = da.fillna(0.0).assign_attrs(da.attrs, dry_samples_as_zero=dry)
    keep = da.attrs
    da = da.reset_coords(drop=True) * float(sim.get("scale", 1.0))
    da.attrs = keep
    if "time_shift" in sim:
        da = da.assign_coords(time=da["time"] + float(sim["time_shift"]))
    return da


def lab_series(
    lab: dict,
) -> tuple[xr.DataArray, tuple[xr.DataArray, xr.DataArray] | None, xr.Dataset]:
    """The laboratory series (and band) a comparison's ``lab`` names, and its Dataset."""
    ds = datasets.load(lab["dataset"], **lab.get("args", {}))
    variable = lab.get("variable", "Z" if "Z" in ds else None)
    if variable not in ds:
        raise LabSpecError(
            f"lab set {lab['dataset']!r} has no variable {variable!r}; has {list(ds.data_vars)}"
        )
    select = lab.get("select", {})
    for dim, value in select.items():
        if dim not in ds.dims:
            raise LabSpecError(f"lab set {lab['dataset']!r} has no dimension {dim!r}")
        have = [str(v) for v in ds[dim].values]
        if str(value) not in have:
            raise LabSpecError(
                f"probe {value!r} missing from the lab set {lab['dataset']!r} ({dim}: {have})"
            )

    def pick(name: str) -> xr.DataArray:
        if name not in ds:
            raise LabSpecError(f"lab set {lab['dataset']!r} has no band variable {name!r}")
        da = ds[name].sel(select) if select else ds[name]
        if variable == "Z":  # fronts are compared non-dimensionally, on T
            da = da.assign_coords(time=ds["T"].values)
            da["time"].attrs = {"units": "1", "long_name": "T = t sqrt(2g/L)"}
        return da.reset_coords(drop=True).assign_attrs(ds[name].attrs)

    series = pick(variable)
    band = None
    if lab.get("band"):
        lo, hi = lab["band"]
        band = (pick(lo), pick(hi))
    return series, band, ds


def compute_comparison(source: Results | xr.Dataset, comparison: dict) -> dict[str, Any]:
    """Metrics of one comparison (see metrics.compare_series / front_error)."""
    name = comparison["name"]
    sim = simulated_series(source, comparison["sim"])
    lab, band, ds = lab_series(comparison["lab"])
    names = (f"{name}: simulation ({_source_name(source)})", f"lab set {ds.attrs['title']}")
    if comparison["sim"]["quantity"] == "front":
        out = front_error(sim, lab, names=names)
    else:
        window = comparison.get("window")
        out = compare_series(
            sim,
            lab,
            band=band,
            window=tuple(window) if window else None,
            peak_mode=comparison.get("peak_mode", "max"),
            names=names,
        )
    out["units"] = str(lab.attrs.get("units", "1"))
    out["lab_dataset"] = comparison["lab"]["dataset"]
    out["citation"] = ds.attrs.get("citation", "")
    return out


def compute_run_metrics(results_path: str | os.PathLike, lab_spec: dict) -> dict[str, Any]:
    """Metrics of one run against every comparison of ``lab_spec`` (JSON-ready).

    ``results_path``: results.h5, or probes.nc (then no ``front`` comparison). Returns
    ``{"schema", "schema_version", "source", "provenance": {code_version, backend,
    device, case_sha256, wall_time, ...}, "comparisons": {name: {metric: value}}}``.
    """
    comps = check_lab_spec(lab_spec)
    source = open_source(results_path)
    try:
        status = source.attrs.get("status", source.attrs.get("hydrosph_status", "complete"))
        if status != "complete":
            # a partial run (results.h5.failed, or a solver still writing) is not measured
            raise LabSpecError(f"{results_path}: run status is {status!r}, not 'complete'")
        prov = dict(source.attrs)
        if not isinstance(source, Results):
            prov = {
                k.removeprefix("hydrosph_"): v for k, v in prov.items() if k.startswith("hydrosph_")
            }
        results = {c["name"]: compute_comparison(source, c) for c in comps}
    finally:
        if isinstance(source, Results):
            source.close()
    keep = ("code_version", "backend", "device", "case_sha256", "ranks", "wall_time", "steps")
    return {
        "schema": METRICS_SCHEMA,
        "schema_version": METRICS_SCHEMA_VERSION,
        "source": str(results_path),
        "provenance": {k: prov[k] for k in keep if k in prov},
        "comparisons": results,
    }


def write_run_metrics(
    results_path: str | os.PathLike, lab_spec: dict, out_path: str | os.PathLike
) -> Path:
    """compute_run_metrics written as JSON to ``out_path`` (temporary name + rename)."""
    out = Path(out_path)
    data = compute_run_metrics(results_path, lab_spec)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=out.name + ".", suffix=".part")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, indent=2, allow_nan=True)
            f.write("\n")
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out
