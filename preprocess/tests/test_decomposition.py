"""/decomposition (docs/formats.md): the cell-to-rank map written by Scene.decomposition,
balanced slabs by particle count, and the checks of both the writer and the reader."""

import h5py
import numpy as np
import pytest
from hydrosph.preprocess import Box, PreprocessError, Scene, read_case_file
from hydrosph.preprocess.decomposition import cell_indices, ranks_of, solver_cells

DP = 0.02


def channel(dim=2):
    """A long 2D (or 3D) channel half full of water along x: 3 m by 0.4 m."""
    if dim == 2:
        s = Scene(2, DP, ((-0.1, 0, -0.1), (3.1, 0, 0.5)))
        s.boundary(Box((0, 0), (3.0, 0.4), name="channel"), layers=3)
        s.fill(Box((0, 0), (3.0, 0.2), name="water"))
    else:
        s = Scene(3, DP, ((-0.1, -0.1, -0.1), (3.1, 0.3, 0.5)))
        s.boundary(Box((0, 0, 0), (3.0, 0.2, 0.4), name="channel"), layers=3)
        s.fill(Box((0, 0, 0), (3.0, 0.2, 0.2), name="water"))
    return s


def counts(path):
    """Particles per rank of a written case by the map's rule (formats.md)."""
    c = read_case_file(path)
    k, d = c.config, c.decomposition
    r = ranks_of(
        c.particles["position"],
        d.cell_rank,
        k["domain_min"],
        k["domain_max"],
        k["h"],
        k["dimension"],
        k.get("periodic", (0, 0, 0)),
    )
    return np.bincount(r, minlength=d.ranks), c


def test_writer_writes_the_contract(tmp_path, physics):
    """A user map: group /decomposition with ranks, method, cell_rank int32 nz x ny x nx
    and its units; read back unchanged. A 2D map may be given as (nz, nx)."""
    s = channel()
    user = np.array([[0, 1, 2], [2, 1, 0]])  # 2 x 3 blocks over z, x
    s.decomposition(cell_rank=user)
    out = tmp_path / "case.h5"
    s.write_case(out, physics)
    with h5py.File(out) as f:
        g = f["decomposition"]
        assert int(g.attrs["ranks"]) == 3 and g.attrs["method"] == "user"
        assert g["cell_rank"].dtype == np.int32 and g["cell_rank"].shape == (2, 1, 3)
        assert g["cell_rank"].attrs["units"] == "1"
        np.testing.assert_array_equal(g["cell_rank"][:, 0, :], user)
    c = read_case_file(out)
    assert c.decomposition.ranks == 3
    np.testing.assert_array_equal(c.decomposition.cell_rank[:, 0, :], user)


@pytest.mark.parametrize("dim,ranks,tol", [(2, 4, 0.07), (2, 7, 0.12), (3, 3, 0.03)])
def test_slabs_are_balanced_by_particle_count(tmp_path, physics, dim, ranks, tol):
    """Slabs along x (the longest axis) at the solver's cell resolution (2h = 2.6 dp,
    one block per solver cell along x): every cut is the cell border nearest to its
    share, so each rank holds N / ranks within the particles of one cell layer (the cut's
    granularity: 42 in 2D, 7 % of the share on 4 ranks and 12 % on 7; 3 % in 3D)."""
    s = channel(dim)
    s.decomposition(ranks)
    out = tmp_path / "case.h5"
    s.write_case(out, physics)
    n, c = counts(out)
    k = c.config
    cells, _ = solver_cells(k["domain_min"], k["domain_max"], k["h"], dim)
    assert c.decomposition.cell_rank.shape == (1, 1, cells[0])
    assert c.decomposition.method == "slabs along x balanced by particle count"
    share = len(c.particles["position"]) / ranks
    i, _ = cell_indices(c.particles["position"], k["domain_min"], k["domain_max"], k["h"], dim)
    layer = np.bincount(i[:, 0]).max()
    assert np.all(np.abs(n - share) <= layer), (n, share, layer)
    assert np.all(np.abs(n - share) <= tol * share), (n, share)


@pytest.mark.parametrize(
    "call,message",
    [
        (dict(cell_rank=np.array([[[0, 2]]]), ranks=2), "rank 2, expected 0 to 1"),
        (dict(cell_rank=np.array([[[0, 0]]]), ranks=2), "rank 1 owns no block"),
        (dict(cell_rank=np.array([[0.0, 1.0]])), "must hold integers"),
        (dict(cell_rank=np.zeros((1, 2, 2), int)), "nz x 1 x nx in a 2D case"),
        (dict(cell_rank=np.zeros(4, int)), "3-D block grid"),
        (dict(ranks=2, axis="w"), "axis must be"),
        (dict(), "give ranks"),
    ],
    ids=["value", "rank-without-block", "dtype", "2d-ny", "shape", "axis", "nothing"],
)
def test_bad_decomposition_is_refused(call, message):
    with pytest.raises(PreprocessError, match=message):
        channel().decomposition(**call)


def test_bad_slab_requests_and_files_are_refused(tmp_path, physics):
    s = channel()
    s.decomposition(500)  # more ranks than the solver can run
    with pytest.raises(PreprocessError, match="at most 64 ranks"):
        s.write_case(tmp_path / "a.h5", physics)
    s.decomposition(64)  # more ranks than cell layers along z
    s.decomposition(64, axis="z")
    with pytest.raises(PreprocessError, match="at least as many cell layers along z"):
        s.write_case(tmp_path / "b.h5", physics)
    assert not list(tmp_path.iterdir())
    # the reader checks the same contract
    s = channel()
    s.decomposition(2)
    out = tmp_path / "case.h5"
    s.write_case(out, physics)
    with h5py.File(out, "a") as f:
        f["decomposition"].attrs["ranks"] = np.int64(1)
    with pytest.raises(PreprocessError, match=r"/decomposition/cell_rank.*rank 1"):
        read_case_file(out)
    with h5py.File(out, "a") as f:
        del f["decomposition"].attrs["ranks"]
    with pytest.raises(PreprocessError, match="/decomposition attribute 'ranks'"):
        read_case_file(out)
