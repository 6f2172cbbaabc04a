"""Frames for ParaView: the XDMF index of results.h5, its read-back check, VTU export.

``results.xdmf`` (formats.md) is an XDMF 3 temporal collection of ``Polyvertex`` grids
whose heavy data stay in results.h5 (HDF DataItems ``results.h5:/frames/NNNNNN/...``), so
ParaView streams one frame at a time. The solver writes it; :func:`write_xdmf` writes the
same index from Python (for a file whose index was lost, and for the tests' synthetic
files), and :func:`check_xdmf` reads an index back through VTK's XDMF reader, the one
ParaView offers as "XDMF Reader", and compares every frame with results.h5.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np
from hydrosph.files import give_plain_mode

from .results import FRAME_FIELDS, open_results

# XDMF NumberType/Precision of the frame datasets' numpy dtypes.
_XDMF_TYPES = {
    "f8": ("Float", 8),
    "f4": ("Float", 4),
    "i8": ("Int", 8),
    "i4": ("Int", 4),
    "u1": ("UChar", 1),
    "i1": ("Char", 1),
}


class XdmfCheckError(ValueError):
    """results.xdmf does not open the frames of results.h5 as they are."""


def _atomic_write_text(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".part")
    try:
        give_plain_mode(tmp)  # an XDMF index is opened by others' ParaView too
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _uniform_grid(
    name: str, time: float | None, g, h5name: str, group: str, indent: str
) -> list[str]:
    """A polyvertex grid over the frame datasets of ``g`` (``h5name:group``)."""
    n = g["position"].shape[0]
    items = [f'{indent}<Grid Name="{name}" GridType="Uniform">']
    if time is not None:
        items.append(f'{indent} <Time Value="{float(time)!r}"/>')
    items += [
        f'{indent} <Topology TopologyType="Polyvertex" NumberOfElements="{n}" '
        'NodesPerElement="1"/>',
        f'{indent} <Geometry GeometryType="XYZ">',
        f'{indent}  <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
        f'Format="HDF">{h5name}:{group}/position</DataItem>',
        f"{indent} </Geometry>",
    ]
    for field in FRAME_FIELDS:
        if field in ("position",) or field not in g:
            continue
        d = g[field]
        ntype, prec = _XDMF_TYPES[d.dtype.str[1:]]
        vector = d.ndim == 2
        dims = f"{n} 3" if vector else f"{n}"
        items += [
            f'{indent} <Attribute Name="{field}" AttributeType='
            f'"{"Vector" if vector else "Scalar"}" Center="Node">',
            f'{indent}  <DataItem Dimensions="{dims}" NumberType="{ntype}" '
            f'Precision="{prec}" Format="HDF">{h5name}:{group}/{field}</DataItem>',
            f"{indent} </Attribute>",
        ]
    items.append(f"{indent}</Grid>")
    return items


def write_xdmf(results_path: str | os.PathLike, out_path: str | os.PathLike | None = None) -> Path:
    """Write the XDMF 3 index of the frames of ``results_path`` (default: beside it).

    A results file of several ranks (schema version 2) gets what the solver writes for
    it: each frame a spatial collection of one grid per rank file with rows that frame.
    """
    results_path = Path(results_path)
    out = Path(out_path) if out_path is not None else results_path.with_suffix(".xdmf")
    # The DataItems name the HDF5 file relative to the index, as ParaView resolves them.
    base = out.resolve().parent
    h5name = escape(os.path.relpath(results_path.resolve(), base))
    grids = []
    with open_results(results_path) as res:
        frames = res._file["frames"] if res.n_frames else {}
        rank_names = [escape(os.path.relpath(p.resolve(), base)) for p in res.rank_files]
        for i, (name, t) in enumerate(zip(res._frame_names, res.frame_times, strict=True)):
            group = f"/frames/{name}"
            if not rank_names:
                grids.append(
                    "\n".join(
                        _uniform_grid(f"frame_{name}", t, frames[name], h5name, group, "    ")
                    )
                )
                continue
            items = [
                f'    <Grid Name="frame_{name}" GridType="Collection" CollectionType="Spatial">',
                f'     <Time Value="{float(t)!r}"/>',
            ]
            for r, (f, rn) in enumerate(zip(res._rank_files, rank_names, strict=True)):
                if res.frame_rank_rows(i)[r] > 0:  # no zero-size DataItems (formats.md)
                    items += _uniform_grid(
                        f"frame_{name}_rank{r}", None, f[group], rn, group, "     "
                    )
            items.append("    </Grid>")
            grids.append("\n".join(items))
    text = "\n".join(
        [
            '<?xml version="1.0" ?>',
            '<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">',
            " <Domain>",
            '  <Grid Name="frames" GridType="Collection" CollectionType="Temporal">',
            *grids,
            "  </Grid>",
            " </Domain>",
            "</Xdmf>",
            "",
        ]
    )
    _atomic_write_text(out, text)
    return out


def check_xdmf(
    xdmf_path: str | os.PathLike, results_path: str | os.PathLike | None = None
) -> list[tuple[float, int]]:
    """Open ``xdmf_path`` with VTK's XDMF reader and compare each frame with results.h5.

    Checks the time steps, the point count and positions of every frame, and that the
    fields are there. Returns ``[(time, n_points), ...]``; raises :class:`XdmfCheckError`
    naming the frame and what differs.
    """
    import pyvista as pv  # VTK is heavy; only this check needs it
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
    from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

    xdmf_path = Path(xdmf_path)
    results_path = Path(results_path) if results_path else xdmf_path.with_suffix(".h5")
    reader = vtkXdmfReader()
    reader.SetFileName(str(xdmf_path))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(sddp.TIME_STEPS()) or ()
    out = []
    with open_results(results_path) as res:
        if len(times) != res.n_frames or not np.allclose(times, res.frame_times):
            raise XdmfCheckError(
                f"{xdmf_path}: time steps {list(times)} differ from the {res.n_frames} "
                f"frames of {results_path} at {res.frame_times.tolist()}"
            )
        for i, t in enumerate(times):
            reader.UpdateTimeStep(t)
            grid = pv.wrap(reader.GetOutputDataObject(0))
            if isinstance(grid, pv.MultiBlock):  # several ranks: one block per rank file
                grid = grid.combine(merge_points=False) if grid.n_blocks else None
            fr = res.frame(i, ("position",))
            if grid is None or grid.n_points != fr["position"].shape[0]:
                got = None if grid is None else grid.n_points
                raise XdmfCheckError(
                    f"{xdmf_path}: frame {i} (t={t}) has {got} points, "
                    f"{results_path} has {fr['position'].shape[0]}"
                )
            if not np.allclose(np.asarray(grid.points), fr["position"]):
                raise XdmfCheckError(f"{xdmf_path}: positions of frame {i} differ from the h5")
            missing = {"velocity", "pressure", "density", "kind"} - set(grid.point_data.keys())
            if missing:
                raise XdmfCheckError(f"{xdmf_path}: frame {i} lacks fields {sorted(missing)}")
            out.append((float(t), int(grid.n_points)))
    return out


def export_vtu(
    results_path: str | os.PathLike, frame_index: int, out_path: str | os.PathLike
) -> Path:
    """Write frame ``frame_index`` as a VTU (one vertex cell per particle) via meshio.

    Point data: every frame field (velocity, density, pressure, kind, id). VTU has no
    time; use :attr:`Results.frame_times` or put the time in the file name. Written to a
    temporary name and renamed.
    """
    out = Path(out_path)
    with open_results(results_path) as res:
        fr = res.frame(frame_index)
    pos = fr.pop("position")
    fr.pop("time")
    fr.pop("step")
    n = pos.shape[0]
    # imported here: reading results needs only h5py, numpy and xarray (the GPU machine
    # runs the MPI tests without meshio)
    import meshio

    mesh = meshio.Mesh(
        points=pos,
        cells=[("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))],
        point_data=dict(fr),
    )
    tmp = out.with_name(out.name + ".part")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out
