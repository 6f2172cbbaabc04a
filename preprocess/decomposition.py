"""The cell-to-rank map of a run over MPI ranks (/decomposition, docs/formats.md).

The map paints a uniform block grid laid over the solver's cell grid: cells of at least
the kernel support 2h from domain_min (core/src/solver/grid_setup.h). Cell i of n along an
axis belongs to block floor((i + 1/2) B / n) of the B blocks along it. A map with B = n is
the cell-to-rank map itself; that is the resolution at which the slabs are balanced here,
so that a cut falls exactly on a cell border of the solver.
"""

from __future__ import annotations

import numpy as np

from .errors import PreprocessError

#: The solver's limit: the ranks that need a cell are a 64-bit mask per cell.
MAX_RANKS = 64
AXES = "xyz"


def solver_cells(domain_min, domain_max, h: float, dimension: int, periodic=(0, 0, 0)):
    """Cells per axis (x, y, z) and their sizes, as the solver lays them (one cell per
    kernel support, grid_setup.h): ceil(L / 2h) cells of float32(2h) along a non-periodic
    axis (the last one may overhang domain_max), floor(L / 2h) cells of float32(L / n)
    along a periodic one; one cell along y in 2D."""
    lo, hi = np.asarray(domain_min, float), np.asarray(domain_max, float)
    support = 2.0 * float(h)
    n, cs = np.ones(3, np.int64), np.ones(3)
    for a in range(3):
        if dimension == 2 and a == 1:
            continue
        length = hi[a] - lo[a]
        if periodic[a]:
            k = max(1, int(np.floor(length / support)))
            while float(np.float32(length / k)) < support and k > 1:
                k -= 1
            n[a], cs[a] = k, float(np.float32(length / k))
        else:
            n[a] = max(1, int(np.ceil(length / support)))
            c = np.float32(support)
            if float(c) < support:
                c = np.nextafter(c, np.float32(np.inf))
            cs[a] = float(c)
    return n, cs


def cell_indices(positions, domain_min, domain_max, h, dimension, periodic=(0, 0, 0)):
    """The solver's cell (ix, iy, iz) of each position: wrapped along periodic axes,
    clamped to the grid (as the solver bins particles)."""
    lo, hi = np.asarray(domain_min, float), np.asarray(domain_max, float)
    n, cs = solver_cells(lo, hi, h, dimension, periodic)
    x = np.array(positions, dtype=float, copy=True).reshape(-1, 3)
    for a in range(3):
        if periodic[a] and not (dimension == 2 and a == 1):
            length = hi[a] - lo[a]
            x[:, a] -= np.floor((x[:, a] - lo[a]) / length) * length
    i = np.floor((x - lo) / cs).astype(np.int64)
    if dimension == 2:
        i[:, 1] = 0
    return np.clip(i, 0, n - 1), n


def ranks_of(positions, cell_rank, domain_min, domain_max, h, dimension, periodic=(0, 0, 0)):
    """The rank that holds each position under the map ``cell_rank`` (nz, ny, nx): the
    rank of the block that holds the centre of the position's cell."""
    m = np.asarray(cell_rank)
    i, n = cell_indices(positions, domain_min, domain_max, h, dimension, periodic)
    blocks = np.array(m.shape[::-1])  # x, y, z
    b = ((2 * i + 1) * blocks) // (2 * n)
    return m[b[:, 2], b[:, 1], b[:, 0]]


def balanced_slabs(
    positions, ranks: int, domain_min, domain_max, h, dimension, periodic=(0, 0, 0), axis=None
):
    """Slabs of cell layers along ``axis`` (default: the longest non-periodic one) with
    about the same particle count each: every cut is the cell border nearest to its share
    k N / ranks, so a rank is off its share by less than one layer's particles. Returns
    (cell_rank of shape nz x ny x nx, one block per cell along the axis, one across it;
    the method string)."""
    where = "Scene.decomposition"
    if isinstance(ranks, bool) or not isinstance(ranks, int | np.integer) or ranks < 1:
        raise PreprocessError(f"ranks must be an integer >= 1, got {ranks!r}", where)
    if ranks > MAX_RANKS:
        raise PreprocessError(
            f"the solver runs on at most {MAX_RANKS} ranks (a 64-bit mask per cell), got {ranks}",
            where,
        )
    lo, hi = np.asarray(domain_min, float), np.asarray(domain_max, float)
    active = [0, 2] if dimension == 2 else [0, 1, 2]
    if axis is None:
        free = [a for a in active if not periodic[a]]
        if not free:
            raise PreprocessError(
                "every axis is periodic: give the slab axis (axis='x', ...)", where
            )
        axis = max(free, key=lambda a: hi[a] - lo[a])
    elif isinstance(axis, str):
        if axis not in AXES:
            raise PreprocessError(f"axis must be 'x', 'y' or 'z', got {axis!r}", where)
        axis = AXES.index(axis)
    if axis not in active:
        raise PreprocessError(f"axis {AXES[int(axis)]} is not an axis of a 2D case", where)
    i, n = cell_indices(positions, lo, hi, h, dimension, periodic)
    layers = int(n[axis])
    if ranks > layers:
        raise PreprocessError(
            f"{ranks} ranks need at least as many cell layers along {AXES[axis]}; the "
            f"domain holds {layers} cells of 2h = {2 * h:g} m",
            where,
        )
    count = np.bincount(i[:, axis], minlength=layers)
    run = np.concatenate([[0], np.cumsum(count)])  # particles below each layer border
    total = run[-1]
    first = [0]
    for k in range(1, ranks):
        # the border nearest to the share, leaving one layer at least for every rank
        lo_b, hi_b = first[-1] + 1, layers - (ranks - k)
        borders = np.arange(lo_b, hi_b + 1)
        first.append(int(borders[np.argmin(np.abs(run[borders] - total * k / ranks))]))
    first.append(layers)
    owner = np.repeat(np.arange(ranks, dtype=np.int32), np.diff(first))
    shape = [1, 1, 1]  # z, y, x
    shape[2 - axis] = layers
    return owner.reshape(shape), f"slabs along {AXES[axis]} balanced by particle count"
