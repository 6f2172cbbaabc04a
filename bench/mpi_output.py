"""Output under MPI (issue 7): what a results.h5 frame costs written three ways.

    python3 bench/mpi_output.py [--sizes 1M,5M] [--ranks 1,2,4] [--frames 5] [--pause 1]
                                [--dir /tmp/hydrosph-mpi-output] [--json out.json]
                                [--solver build/cpu/hydrosph-solve [--insitu-dp 0.022]
                                 [--insitu-steps 10] [--insitu-ranks 1,2] [--backend cpu]]
    python3 bench/mpi_output.py --markdown out.json     # the table of docs/benchmarks.md

On the GPU machine (the CUDA build of bench/gpu_check.sh; expected well under 4 minutes:
the microbenchmark took 93-220 s on the 2-core development machine):

    python3 bench/mpi_output.py --json $OUT/mpi_output.json \
        --solver build/cuda/hydrosph-solve --backend cuda --insitu-dp 0.01

Needs mpi4py, h5py, numpy and `mpirun` (Open MPI); no network. The driver starts
`mpirun --oversubscribe -np N <this python> bench/mpi_output.py --worker ...` for each size
and rank count. Each worker holds its share of a frame of the real results.h5 layout
(docs/formats.md: id int64, position float64 x3, velocity float32 x3, density float32,
pressure float32, kind uint8, 53 bytes a particle, with the solver's units/long_name
attributes; contiguous, uncompressed, as core/src/io/h5.cpp writes them) and writes
`--frames` frames, one after another, into files opened once (as the solver appends frames
to its open results.h5.part):

- `gather` (a, what the solver did for frames before per-rank files, and does for checkpoints:
  SolverImpl::gather_to_root + ResultsWriter::write_frame):
  every rank packs its rows as the solver's 64-byte `Row` (position, velocity, density,
  mass, group, id, rank, kind), rank 0 gathers them (sizes, then the rows: MPI_Gatherv),
  unpacks them into fields, computes the Tait pressure and writes the frame with serial HDF5.
- `gather_fields` (a'): the same with one MPI_Gatherv per field (id, position, velocity,
  density, kind: 45 bytes a particle on the wire instead of 64).
- `perrank` (b): every rank writes its own rows into its own file
  (results.rank0000.h5, ...; the same /frames/NNNNNN layout) with serial HDF5; rank 0
  gathers only the row counts. After the last frame rank 0 writes one results.xdmf that
  references all of them (a temporal collection of spatial collections, one polyvertex grid
  per rank file), timed separately, then checked: every path it names is read back.
- `parallel` (c): one file opened with the MPI-IO driver; datasets created collectively and
  each rank's rows written at its offset (MPI_Exscan of the counts) with collective I/O.
  Only where h5py is built with MPI (h5py.get_config().mpi); otherwise recorded as not
  available, with the reason.

The options run one after another in each mpirun, in an order rotated from run to run,
each after an os.sync() and `--pause` seconds (so that one option's write-back does not
land on the next). A frame's time is from a barrier to the last rank done (rank 0's write
for gather): the write ends with H5Fflush as the solver's does, so it reaches the page
cache, not the disk (the MPI-IO driver's flush also syncs the file: MPI_File_sync);
`fsync_s` is the time that an fsync of the frame's file(s) takes after it (what getting it
to the disk would add), reported beside. Times are medians over the frames (the first
frame included); bandwidth is 53 bytes x particles / frame time.

Sizes: `1M` and `5M` are the SPHERIC 2 benchmark cases' counts (1,047,844 and 4,907,674
particles, bench/run.py), so that the per-frame cost can be set against the solver's
measured H100 step time (docs/benchmarks.md, commit e240493: 5.61e8 and 5.25e8 particle
force-evaluations/s, two evaluations a step, 67.3 s and 609.6 s wall per simulated
second): `relative` in the JSON gives the frame time in steps and the fraction of the run
that output takes at frame intervals of 0.01, 0.05 and 0.1 s of simulated time, on one
GPU and on N GPUs with ideal strong scaling of the step (step time / N). Other sizes:
a number with optional k/M suffix (e.g. 200k), step time 2 N / 5.5e8 s and dt scaled
as dp (N^-1/3) from the 1 M case's 5.56e-5 s.

In situ (`--solver`): the SPHERIC 2 case (bench/spheric2_case.py) at `--insitu-dp` run
`--insitu-steps` steps by the real solver with a frame every step against frames only at
the start and the end (output_interval 0), on each of `--insitu-ranks` ranks (one thread
a rank); the solver's own cost of a frame is the difference of its time outside the step
loop (results.h5 wall_time - step_wall_time) over the difference of frame counts, which
leaves out the noise of the steps themselves; the plain wall-time difference is reported
beside.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
BYTES_PER_PARTICLE = 8 + 24 + 12 + 4 + 4 + 1  # id, position, velocity, density, pressure, kind
OPTIONS = ("gather", "gather_fields", "perrank", "parallel")
NAMED_SIZES = {"1M": 1_047_844, "5M": 4_907_674}
# H100 figures of docs/benchmarks.md (commit e240493, spheric2): particle force-evaluations
# per second (two evaluations a step) and wall seconds per simulated second
REFERENCE = {
    1_047_844: {"force_evaluations_per_s": 5.61e8, "wall_per_simulated_s": 67.3},
    4_907_674: {"force_evaluations_per_s": 5.25e8, "wall_per_simulated_s": 609.6},
}
FRAME_INTERVALS = (0.01, 0.05, 0.1)
RHO0, C0, GAMMA = 1000.0, 20 * np.sqrt(9.81 * 0.55), 7.0

# the solver's gather row (core/src/solver/solver_impl.h, struct Row), C layout: 64 bytes
ROW = np.dtype(
    [
        ("pos", "<f8", (3,)),
        ("vel", "<f4", (3,)),
        ("rho", "<f4"),
        ("mass", "<f4"),
        ("group", "<i4"),
        ("id", "<i4"),
        ("rank", "<i4"),
        ("kind", "u1"),
    ],
    align=True,
)
FIELDS = (  # name, dtype, components, units, long_name (ResultsWriter::write_frame)
    ("id", np.int64, 1, "1", "particle row in case.h5"),
    ("position", np.float64, 3, "m", "position"),
    ("velocity", np.float32, 3, "m/s", "velocity"),
    ("density", np.float32, 1, "kg/m3", "density"),
    ("pressure", np.float32, 1, "Pa", "pressure (Tait EOS)"),
    ("kind", np.uint8, 1, "1", "0 fluid, 1 boundary, 2 lj boundary"),
)
XDMF_TYPES = {  # name -> AttributeType, NumberType, Precision (ResultsWriter::write_xdmf)
    "velocity": ("Vector", "Float", 4),
    "density": ("Scalar", "Float", 4),
    "pressure": ("Scalar", "Float", 4),
    "kind": ("Scalar", "UChar", 1),
    "id": ("Scalar", "Int", 8),
}


def parse_size(s: str) -> int:
    if s in NAMED_SIZES:
        return NAMED_SIZES[s]
    m = re.fullmatch(r"([0-9.]+)([kKmM]?)", s)
    if not m:
        raise SystemExit(f"bad size {s!r} (1M, 5M, 200k, 300000)")
    return int(float(m[1]) * {"": 1, "k": 1e3, "K": 1e3, "m": 1e6, "M": 1e6}[m[2]])


# ---------------------------------------------------------------- worker (under mpirun)


def pressure(rho: np.ndarray) -> np.ndarray:
    """Tait pressure in float32 as TaitEos::pressure computes it (gamma = 7: x^2 x^2 x^2 x)."""
    b = np.float32(C0 * C0 * RHO0 / GAMMA)
    x = rho * np.float32(1 / RHO0)
    x2 = x * x
    return b * (x2 * x2 * x2 * x - np.float32(1))


def local_rows(n_total: int, rank: int, size: int, seed: int = 7) -> tuple[np.ndarray, int]:
    """This rank's particles as the solver's rows, and its offset in the global order."""
    base, extra = divmod(n_total, size)
    n = base + (1 if rank < extra else 0)
    off = rank * base + min(rank, extra)
    g = np.random.default_rng(seed + rank)
    r = np.zeros(n, ROW)
    r["pos"] = g.random((n, 3)) * (3.22, 1.0, 1.0)
    r["vel"] = g.normal(0, 1, (n, 3)).astype(np.float32)
    r["rho"] = (RHO0 * (1 + 0.01 * g.random(n))).astype(np.float32)
    r["mass"] = 1e-3
    r["id"] = off + np.arange(n, dtype=np.int32)  # the solver keeps int32 ids (HostState)
    r["rank"] = rank
    r["kind"] = (g.random(n) < 0.3).astype(np.uint8)
    return r, off


def offsets(counts: list[int]) -> list[int]:
    """Exclusive prefix sum: where each rank's part starts (Gatherv displacements)."""
    out, acc = [], 0
    for c in counts:
        out.append(acc)
        acc += int(c)
    return out


def fields_of(rows: np.ndarray) -> dict[str, np.ndarray]:
    """Rows to the frame's datasets (HostState -> write_frame: id as int64, pressure)."""
    return {
        "id": rows["id"].astype(np.int64),
        "position": np.ascontiguousarray(rows["pos"]),
        "velocity": np.ascontiguousarray(rows["vel"]),
        "density": np.ascontiguousarray(rows["rho"]),
        "pressure": pressure(rows["rho"]),
        "kind": np.ascontiguousarray(rows["kind"]),
    }


def write_frame_serial(f, k: int, data: dict[str, np.ndarray], t: float) -> None:
    g = f.create_group(f"/frames/{k:06d}")
    g.attrs["time"] = t
    g.attrs["step"] = np.int64(k)
    for name, _, _, units, ln in FIELDS:
        d = g.create_dataset(name, data=data[name])
        d.attrs["units"] = units
        d.attrs["long_name"] = ln
    fr = f["/frames"]
    fr.attrs["count"] = np.int64(k + 1)
    f.flush()


def fsync_path(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def xdmf_perrank(path: Path, files: list[str], counts: list[list[int]], times: list[float]) -> str:
    """results.xdmf over per-rank files: a temporal collection of spatial collections."""
    out = [
        '<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n <Domain>\n',
        '  <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n',
    ]
    for k, (t, cs) in enumerate(zip(times, counts, strict=True)):
        out.append(
            f'   <Grid Name="frame{k}" GridType="Collection" CollectionType="Spatial">\n'
            f'    <Time Value="{t!r}"/>\n'
        )
        g = f"/frames/{k:06d}"
        for r, (h5, n) in enumerate(zip(files, cs, strict=True)):
            out.append(
                f'    <Grid Name="frame{k}_rank{r}" GridType="Uniform">\n'
                f'     <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
                '     <Geometry GeometryType="XYZ">\n'
                f'      <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
                f'Format="HDF">{h5}:{g}/position</DataItem>\n     </Geometry>\n'
            )
            for name, (at, nt, prec) in XDMF_TYPES.items():
                dims = f"{n} 3" if name == "velocity" else f"{n}"
                out.append(
                    f'     <Attribute Name="{name}" AttributeType="{at}" Center="Node">\n'
                    f'      <DataItem Dimensions="{dims}" NumberType="{nt}" Precision="{prec}" '
                    f'Format="HDF">{h5}:{g}/{name}</DataItem>\n     </Attribute>\n'
                )
            out.append("    </Grid>\n")
        out.append("   </Grid>\n")
    out.append("  </Grid>\n </Domain>\n</Xdmf>\n")
    text = "".join(out)
    tmp = path.with_suffix(".xdmf.part")
    tmp.write_text(text)
    tmp.rename(path)
    return text


def check_xdmf(path: Path) -> int:
    """Every DataItem of the XDMF is read back: the dataset exists with the stated shape."""
    import h5py

    root = ET.parse(path).getroot()
    opened: dict[str, h5py.File] = {}
    n = 0
    try:
        for item in root.iter("DataItem"):
            fname, dset = item.text.strip().split(":", 1)
            f = opened.get(fname) or opened.setdefault(fname, h5py.File(path.parent / fname, "r"))
            shape = tuple(int(x) for x in item.attrib["Dimensions"].split())
            if f[dset].shape != shape:
                raise SystemExit(f"{path}: {fname}:{dset} has shape {f[dset].shape}, not {shape}")
            n += 1
    finally:
        for f in opened.values():
            f.close()
    return n


def worker(a: argparse.Namespace) -> None:
    import h5py
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rank, size = comm.rank, comm.size
    n_total = a.particles
    rows, off = local_rows(n_total, rank, size)
    n = len(rows)
    result: dict = {"particles": n_total, "ranks": size, "frames": a.frames, "options": {}}
    opts = a.options.split(",")
    k0 = a.rotate % len(opts)  # the driver rotates the order from run to run
    for opt in opts[k0:] + opts[:k0]:
        if opt == "parallel" and not h5py.get_config().mpi:
            result["options"][opt] = {
                "available": False,
                "reason": f"h5py {h5py.version.version} (HDF5 {h5py.version.hdf5_version}) "
                "is built without MPI (h5py.get_config().mpi is False): no MPI-IO driver",
            }
            continue
        d = Path(a.dir) / f"{opt}-{n_total}-{size}"
        if rank == 0:
            shutil.rmtree(d, ignore_errors=True)
            d.mkdir(parents=True)
            # what the last option wrote or deleted reaches the disk before this one starts
            os.sync()
            time.sleep(a.pause)
        comm.Barrier()
        phases: dict[str, list[float]] = {}
        frame_s: list[float] = []
        fsync_s: list[float] = []

        def note(name: str, dt: float, phases: dict = phases) -> None:
            phases.setdefault(name, []).append(dt)

        # files opened once per run, outside the frames (the solver opens results.h5.part
        # at the start)
        if opt in ("gather", "gather_fields"):
            files = [d / "results.h5"] if rank == 0 else []
            f = h5py.File(files[0], "w") if rank == 0 else None
        elif opt == "perrank":
            files = [d / f"results.rank{rank:04d}.h5"]
            f = h5py.File(files[0], "w")
        else:
            files = [d / "results.h5"]
            f = h5py.File(files[0], "w", driver="mpio", comm=comm)
        if f is not None:
            f.create_group("/frames")
        counts_per_frame: list[list[int]] = []
        times: list[float] = []
        for k in range(a.frames):
            t_sim = 0.01 * k
            comm.Barrier()
            t0 = time.perf_counter()
            if opt == "gather":
                sizes = comm.gather(n * ROW.itemsize, root=0)
                if rank == 0:
                    allrows = np.empty(n_total, ROW)
                    displs = offsets(sizes)
                    recv = [allrows.view(np.uint8), (sizes, displs), MPI.BYTE]
                else:
                    recv = None
                comm.Gatherv([rows.view(np.uint8), MPI.BYTE], recv, root=0)
                t1 = time.perf_counter()
                note("gather_s", t1 - t0)
                if rank == 0:
                    data = fields_of(allrows)
                    t2 = time.perf_counter()
                    note("unpack_s", t2 - t1)
                    write_frame_serial(f, k, data, t_sim)
                    note("write_s", time.perf_counter() - t2)
                    del allrows, data
            elif opt == "gather_fields":
                counts = comm.gather(n, root=0)
                mine = {
                    "id": rows["id"].astype(np.int64),
                    "position": np.ascontiguousarray(rows["pos"]),
                    "velocity": np.ascontiguousarray(rows["vel"]),
                    "density": np.ascontiguousarray(rows["rho"]),
                    "kind": np.ascontiguousarray(rows["kind"]),
                }
                data = {}
                for name, dt, comp, _, _ in FIELDS:
                    if name == "pressure":
                        continue
                    if rank == 0:
                        buf = np.empty((n_total, 3) if comp == 3 else n_total, dt)
                        c = [x * comp for x in counts]
                        displs = offsets(c)
                        recv = [buf, (c, displs)]
                        data[name] = buf
                    else:
                        recv = None
                    comm.Gatherv(mine[name], recv, root=0)
                t1 = time.perf_counter()
                note("gather_s", t1 - t0)
                if rank == 0:
                    data["pressure"] = pressure(data["density"])
                    t2 = time.perf_counter()
                    note("unpack_s", t2 - t1)
                    write_frame_serial(f, k, data, t_sim)
                    note("write_s", time.perf_counter() - t2)
                del data, mine
            elif opt == "perrank":
                data = fields_of(rows)
                counts = comm.gather(n, root=0)
                t1 = time.perf_counter()
                note("prepare_s", t1 - t0)
                write_frame_serial(f, k, data, t_sim)
                note("write_s", time.perf_counter() - t1)
                if rank == 0:
                    counts_per_frame.append(counts)
                del data
            else:  # parallel
                data = fields_of(rows)
                start = comm.exscan(n) or 0
                t1 = time.perf_counter()
                note("prepare_s", t1 - t0)
                g = f.create_group(f"/frames/{k:06d}")
                g.attrs["time"] = t_sim
                g.attrs["step"] = np.int64(k)
                for name, dt, comp, units, ln in FIELDS:
                    shape = (n_total, 3) if comp == 3 else (n_total,)
                    ds = g.create_dataset(name, shape=shape, dtype=dt)
                    ds.attrs["units"] = units
                    ds.attrs["long_name"] = ln
                    with ds.collective:
                        ds[start : start + n] = data[name]
                f["/frames"].attrs["count"] = np.int64(k + 1)
                f.flush()
                note("write_s", time.perf_counter() - t1)
                del data
            times.append(t_sim)
            mine_s = time.perf_counter() - t0
            frame_s.append(comm.allreduce(mine_s, op=MPI.MAX))
            comm.Barrier()
            t0 = time.perf_counter()
            if opt == "perrank" or rank == 0:
                for p in files:
                    fsync_path(p)
            fsync_s.append(comm.allreduce(time.perf_counter() - t0, op=MPI.MAX))
        if f is not None:
            f.close()
        comm.Barrier()
        res = {
            "available": True,
            "frame_s_median": statistics.median(frame_s),
            "frame_s_min": min(frame_s),
            "frame_s_max": max(frame_s),
            "frame_s": frame_s,
            "fsync_s_median": statistics.median(fsync_s),
            "bandwidth_MB_per_s": BYTES_PER_PARTICLE * n_total / statistics.median(frame_s) / 1e6,
            "bytes_per_frame": BYTES_PER_PARTICLE * n_total,
        }
        # phase medians: rank 0's (gather) or the slowest rank's (perrank, parallel)
        names = ("gather_s", "unpack_s", "write_s") if "gather" in opt else ("prepare_s", "write_s")
        for name in names:  # every rank takes part; a phase a rank has not run counts 0
            med = statistics.median(phases[name]) if name in phases else 0.0
            res[name + "_median"] = comm.allreduce(med, op=MPI.MAX)
        if opt == "perrank":
            all_files = comm.gather(files[0].name, root=0)
            if rank == 0:
                t0 = time.perf_counter()
                xdmf_perrank(d / "results.xdmf", all_files, counts_per_frame, times)
                res["xdmf_s"] = time.perf_counter() - t0
                res["xdmf_bytes"] = (d / "results.xdmf").stat().st_size
                res["xdmf_items_checked"] = check_xdmf(d / "results.xdmf")
        if rank == 0:
            res["file_bytes"] = sum(p.stat().st_size for p in d.iterdir())
            result["options"][opt] = res
        comm.Barrier()
        if rank == 0 and not a.keep:
            shutil.rmtree(d, ignore_errors=True)
        comm.Barrier()
    if rank == 0:
        result["h5py"] = h5py.version.version
        result["hdf5"] = h5py.version.hdf5_version
        result["h5py_mpi"] = bool(h5py.get_config().mpi)
        result["mpi"] = MPI.Get_library_version().splitlines()[0].strip()
        Path(a.result).write_text(json.dumps(result))


# ---------------------------------------------------------------- driver


def mpi_env() -> dict:
    return dict(
        os.environ,
        OMPI_ALLOW_RUN_AS_ROOT="1",
        OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
        OMPI_MCA_rmaps_base_oversubscribe="1",
    )


def machine() -> dict:
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info = {"host": socket.gethostname(), "cpu": cpu, "cores": os.cpu_count()}
    try:
        git = ["git", "-C", str(HERE.parent)]
        info["commit"] = subprocess.run(
            [*git, "describe", "--always", "--dirty"], capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        pass
    return info


def storage(d: Path) -> dict:
    """The file system the frames go to (df) and its block device, where it can be seen."""
    out = {}
    r = subprocess.run(["df", "-PT", str(d)], capture_output=True, text=True)
    if r.returncode == 0 and len(r.stdout.splitlines()) > 1:
        dev, fstype, size, *_ = r.stdout.splitlines()[1].split()
        out = {"device": dev, "fs": fstype, "size_GB": int(size) * 1024 / 1e9}
        name = Path(dev).name
        rot = Path(f"/sys/block/{name}/queue/rotational")
        if rot.exists():
            out["rotational"] = rot.read_text().strip() == "1"
    return out


def parallel_hdf5_here() -> dict:
    """Whether parallel HDF5 can be had: h5pcc, the Debian package, h5py's MPI build."""
    info: dict = {"h5pcc": shutil.which("h5pcc")}
    if shutil.which("dpkg-query"):
        r = subprocess.run(
            ["dpkg-query", "-W", "-f", "${Status} ${Version}", "libhdf5-openmpi-dev"],
            capture_output=True,
            text=True,
        )
        info["libhdf5-openmpi-dev"] = r.stdout.strip() if r.returncode == 0 else "not installed"
    try:
        import h5py

        info["h5py"] = h5py.version.version
        info["h5py_hdf5"] = h5py.version.hdf5_version
        info["h5py_mpi"] = bool(h5py.get_config().mpi)
    except ImportError as e:
        info["h5py"] = f"missing: {e}"
    return info


def relative(particles: int, frame_s: float, ranks: int) -> dict:
    """The frame against the solver's H100 step: in steps and as a fraction of the run."""
    ref = REFERENCE.get(particles)
    if ref:
        step = 2 * particles / ref["force_evaluations_per_s"]
        dt = step / ref["wall_per_simulated_s"]
        src = "measured H100 figures (docs/benchmarks.md, e240493)"
    else:
        step = 2 * particles / 5.5e8
        dt = 5.56e-5 * (particles / 1_047_844) ** (-1 / 3)
        src = "scaled from the 1 M H100 figures"
    out = {"step_s_1gpu": step, "dt_s": dt, "source": src, "frame_in_steps_1gpu": frame_s / step}
    out["frame_in_steps_ngpu"] = frame_s / (step / ranks)
    for interval in FRAME_INTERVALS:
        between = interval / dt * step  # wall seconds of stepping between two frames
        out[f"fraction_at_{interval}s_1gpu"] = frame_s / (frame_s + between)
        out[f"fraction_at_{interval}s_ngpu"] = frame_s / (frame_s + between / ranks)
    return out


def run_micro(a: argparse.Namespace, sizes: list[int], ranks: list[int]) -> list[dict]:
    rows = []
    for p in sizes:
        for n in ranks:
            with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as t:
                res_path = Path(t.name)
            cmd = [
                "mpirun",
                "--oversubscribe",
                "-np",
                str(n),
                sys.executable,
                str(Path(__file__).resolve()),
                "--worker",
                "--particles",
                str(p),
                "--frames",
                str(a.frames),
                "--options",
                a.options,
                "--dir",
                str(a.dir),
                "--result",
                str(res_path),
                "--rotate",
                str(len(rows)),
                "--pause",
                str(a.pause),
            ] + (["--keep"] if a.keep else [])
            t0 = time.time()
            r = subprocess.run(cmd, env=mpi_env(), capture_output=True, text=True)
            if r.returncode != 0:
                msg = f"{p} particles on {n} ranks: worker failed ({r.returncode}): "
                msg += r.stderr[-2000:]
                print(msg, file=sys.stderr, flush=True)
                rows.append({"particles": p, "ranks": n, "error": msg})
                continue
            res = json.loads(res_path.read_text())
            res_path.unlink()
            res["wall_s"] = time.time() - t0
            for o in res["options"].values():
                if o.get("available"):
                    o["relative"] = relative(p, o["frame_s_median"], n)
            res["order"] = a.options.split(",")
            k0 = len(rows) % len(res["order"])
            res["order"] = res["order"][k0:] + res["order"][:k0]
            rows.append(res)
            print_micro_row(res)
    return rows


def print_micro_row(res: dict) -> None:
    for opt, o in res["options"].items():
        if not o.get("available"):
            print(f"{res['particles']:>9,} x{res['ranks']} {opt:>13}: {o['reason']}", flush=True)
            continue
        rel = o["relative"]
        extra = ""
        if "xdmf_s" in o:
            extra = f", xdmf {1e3 * o['xdmf_s']:.1f} ms for {res['frames']} frames"
        ph = ", ".join(
            f"{k[:-9]} {v:.3f}"
            for k, v in o.items()
            if k.endswith("_s_median") and k[:-9] != "frame" and k[:-9] != "fsync"
        )
        print(
            f"{res['particles']:>9,} x{res['ranks']} {opt:>13}: frame {o['frame_s_median']:.3f} s "
            f"({o['bandwidth_MB_per_s']:.0f} MB/s; {ph}), fsync {o['fsync_s_median']:.3f} s, "
            f"{rel['frame_in_steps_1gpu']:.0f} H100 steps, "
            f"{100 * rel['fraction_at_0.01s_ngpu']:.1f} % of the run at 0.01 s frames on "
            f"{res['ranks']} GPU(s){extra}",
            flush=True,
        )


def print_markdown(rows: list[dict]) -> None:
    """One markdown row per size, ranks and option (docs/benchmarks.md)."""
    print(
        "\n| particles | ranks | option | frame median (min) | + fsync | MB/s | "
        "H100 steps (1 GPU) | run share at 0.01 s / 0.05 s frames, N GPUs |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for res in rows:
        for opt, o in res.get("options", {}).items():
            if not o.get("available"):
                print(f"| {res['particles']:,} | {res['ranks']} | {opt} | not available | | | | |")
                continue
            r = o["relative"]
            print(
                f"| {res['particles']:,} | {res['ranks']} | {opt} | "
                f"{o['frame_s_median']:.3f} s ({o['frame_s_min']:.3f}) | "
                f"{o['fsync_s_median']:.3f} s | {o['bandwidth_MB_per_s']:.0f} | "
                f"{r['frame_in_steps_1gpu']:.0f} | {100 * r['fraction_at_0.01s_ngpu']:.0f} % / "
                f"{100 * r['fraction_at_0.05s_ngpu']:.0f} % |"
            )


def run_insitu(a: argparse.Namespace) -> dict:
    sys.path.insert(0, str(HERE))
    import h5py
    import spheric2_case

    work = Path(a.dir) / "insitu"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    out: dict = {"dp": a.insitu_dp, "steps": a.insitu_steps, "backend": a.backend, "runs": []}
    cases = {}
    for mode, interval in (("none", 0.0), ("every_step", 1e-9)):
        cases[mode] = work / f"case_{mode}.h5"
        n, _ = spheric2_case.write(str(cases[mode]), a.insitu_dp, output_interval=interval)
    out["particles"] = n
    for ranks in [int(x) for x in a.insitu_ranks.split(",")]:
        got = {}
        for mode in ("none", "every_step"):
            res = work / f"r{ranks}_{mode}" / "results.h5"
            cmd = [
                str(Path(a.solver).resolve()),
                str(cases[mode]),
                "-o",
                str(res),
                "--backend",
                a.backend,
                "--threads",
                str(a.threads),
                "--max-steps",
                str(a.insitu_steps),
                "--quiet",
            ]
            if ranks > 1:
                cmd = ["mpirun", "--oversubscribe", "-np", str(ranks), *cmd]
            t0 = time.time()
            r = subprocess.run(cmd, env=mpi_env(), capture_output=True, text=True)
            wall_outside = time.time() - t0
            if r.returncode != 0:
                msg = f"in situ {mode} on {ranks} ranks failed ({r.returncode}): {r.stderr[-2000:]}"
                print(msg, file=sys.stderr, flush=True)
                out["runs"].append({"ranks": ranks, "mode": mode, "error": msg})
                break
            with h5py.File(res) as f:
                at = f.attrs
                got[mode] = {
                    "ranks": ranks,
                    "mode": mode,
                    "frames": int(f["frames"].attrs["count"]),
                    "steps": int(at["steps"]),
                    "wall_time_s": float(at["wall_time"]),
                    "step_wall_time_s": float(at["step_wall_time"]),
                    "outside_steps_s": float(at["wall_time"]) - float(at["step_wall_time"]),
                    "process_wall_s": wall_outside,
                    "code_version": str(at["code_version"]),
                    "device": str(at["device"]),
                }
            out["runs"].append(got[mode])
            shutil.rmtree(res.parent, ignore_errors=True)
        if len(got) == 2:
            e, z = got["every_step"], got["none"]
            df = e["frames"] - z["frames"]
            s = {
                "ranks": ranks,
                "extra_frames": df,
                "frame_s_outside_steps": (e["outside_steps_s"] - z["outside_steps_s"]) / df,
                "frame_s_wall": (e["wall_time_s"] - z["wall_time_s"]) / df,
                "step_s": z["step_wall_time_s"] / z["steps"],
            }
            out.setdefault("per_frame", []).append(s)
            print(
                f"in situ {n:,} particles x{ranks}: {df} extra frames, "
                f"{s['frame_s_outside_steps']:.3f} s a frame outside the steps "
                f"({s['frame_s_wall']:.3f} s by wall time), step {s['step_s']:.3f} s",
                flush=True,
            )
    shutil.rmtree(work, ignore_errors=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--sizes", default="1M,5M", help="1M, 5M (the SPHERIC 2 counts) or N[k|M]")
    ap.add_argument("--ranks", default="1,2,4")
    ap.add_argument("--frames", type=int, default=5, help="frames per run; medians over them")
    ap.add_argument("--options", default=",".join(OPTIONS))
    ap.add_argument("--dir", default="/tmp/hydrosph-mpi-output", help="where the files go")
    ap.add_argument("--json", default="", help="write all results here")
    ap.add_argument("--keep", action="store_true", help="keep the written files")
    ap.add_argument("--pause", type=float, default=1.0, help="s after a sync between options")
    ap.add_argument("--solver", default="", help="also measure the solver in situ")
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--threads", type=int, default=1, help="solver threads a rank (in situ)")
    ap.add_argument("--insitu-dp", type=float, default=0.022, help="0.022: 140 k, 0.01: 1 M")
    ap.add_argument("--insitu-steps", type=int, default=10)
    ap.add_argument("--insitu-ranks", default="1,2")
    ap.add_argument("--skip-micro", action="store_true", help="only the in situ runs")
    ap.add_argument("--markdown", default="", help="print the table of a JSON written before")
    # worker
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--particles", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--result", default="", help=argparse.SUPPRESS)
    ap.add_argument("--rotate", type=int, default=0, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(a)
        return
    if a.markdown:
        print_markdown(json.loads(Path(a.markdown).read_text())["micro"])
        return
    if shutil.which("mpirun") is None:
        raise SystemExit("mpirun not found (Open MPI: make setup)")
    Path(a.dir).mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    report = {
        "machine": machine(),
        "storage": storage(Path(a.dir)),
        "parallel_hdf5": parallel_hdf5_here(),
        "python": sys.executable,
        "bytes_per_particle": BYTES_PER_PARTICLE,
        "reference_h100": {str(k): v for k, v in REFERENCE.items()},
    }
    print(json.dumps({k: report[k] for k in ("machine", "storage", "parallel_hdf5")}), flush=True)
    sizes = [parse_size(s) for s in a.sizes.split(",") if s]
    ranks = [int(r) for r in a.ranks.split(",") if r]
    if not a.skip_micro:
        report["micro"] = run_micro(a, sizes, ranks)
        print_markdown(report["micro"])
    if a.solver:
        report["insitu"] = run_insitu(a)
    report["total_wall_s"] = time.time() - t0
    print(f"total {report['total_wall_s']:.0f} s", flush=True)
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
