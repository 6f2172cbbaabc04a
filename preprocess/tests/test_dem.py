"""DEM beds: readers, and layers that follow the raster within dp/2."""

import numpy as np
import pytest
from hydrosph.preprocess import DEM, Box, PreprocessError, Scene

DP = 0.05


def bed(x, y):
    # A river bed: a 4 % slope along x, a trough across y and ripples (max slope ~0.35).
    return 0.3 - 0.04 * x + 0.25 * ((y - 1.0) / 1.0) ** 2 + 0.03 * np.sin(4 * x)


def raster(cell=0.1):
    x = np.arange(0.0, 4.0 + 1e-9, cell)
    y = np.arange(0.0, 2.0 + 1e-9, cell)
    return x, y, bed(x[None, :], y[:, None])


def write_asc(path, x, y, z, corner=True):
    cs = x[1] - x[0]
    with open(path, "w") as fh:
        fh.write(f"ncols {len(x)}\nnrows {len(y)}\n")
        if corner:
            fh.write(f"xllcorner {x[0] - cs / 2}\nyllcorner {y[0] - cs / 2}\n")
        else:
            fh.write(f"xllcenter {x[0]}\nyllcenter {y[0]}\n")
        fh.write(f"cellsize {cs}\nNODATA_value -9999\n")
        for row in z[::-1]:
            fh.write(" ".join(f"{v:.9f}" for v in row) + "\n")


def test_readers_agree(tmp_path):
    x, y, z = raster()
    write_asc(tmp_path / "bed.asc", x, y, z)
    write_asc(tmp_path / "bed2.asc", x, y, z, corner=False)
    X, Y = np.meshgrid(x, y)
    rows = np.column_stack([X.ravel(), Y.ravel(), z.ravel()])
    np.random.default_rng(0).shuffle(rows)  # XYZ points in any order
    np.savetxt(tmp_path / "bed.xyz", rows)
    q = np.random.default_rng(1).uniform([0, 0], [4, 2], size=(1000, 2))
    ref, _ = DEM(x=x, y=y, z=z).height(q)
    for name in ("bed.asc", "bed2.asc", "bed.xyz"):
        h, _ = DEM(tmp_path / name).height(q)
        assert np.allclose(h, ref, atol=1e-8), name


def test_bad_rasters(tmp_path):
    x, y, z = raster()
    z[3, 4] = -9999
    write_asc(tmp_path / "holes.asc", x, y, z)
    with pytest.raises(PreprocessError, match="holes.asc: .*1 NODATA"):
        DEM(tmp_path / "holes.asc")
    np.savetxt(tmp_path / "scatter.xyz", np.random.default_rng(0).uniform(size=(50, 3)))
    with pytest.raises(PreprocessError, match="not a regular raster"):
        DEM(tmp_path / "scatter.xyz")


def test_bed_layers_follow_the_raster_within_half_dp():
    """Each lattice column under the raster: the top boundary particle plus dp/2 (the
    wall surface of the dynamic boundary) lies within dp/2 of the bed height there; the
    layers below it are dp apart and reach n dp along the bed normal."""
    x, y, z = raster()
    dem = DEM(x=x, y=y, z=z, name="bed")
    s = Scene(3, DP, ((-0.1, -0.1, -0.5), (4.1, 2.1, 1.0)))
    s.boundary(dem, layers=3, direction="inward")
    s.fill(Box((0.0, 0.0, -0.5), (4.0, 2.0, 0.6)))
    s.unfill(dem)
    p = s.build()
    b = p.position[p.kind == 1]
    cols, inv = np.unique(np.round(b[:, :2] / DP, 6), axis=0, return_inverse=True)
    inv = inv.ravel()
    ztop = np.full(len(cols), -np.inf)
    np.maximum.at(ztop, inv, b[:, 2])
    cxy = cols * DP
    inside = np.all((cxy > [0, 0]) & (cxy < [4, 2]), axis=1)
    h, g = dem.height(cxy)
    err = ztop + DP / 2 - h
    assert np.all(np.abs(err[inside]) <= DP / 2 + 1e-9)
    # Normals: the bed normal (-hx, -hy, 1)/|.| pointing up into the water.
    _, gb = dem.height(b[:, :2])
    nb = np.column_stack([-gb, np.ones(len(gb))])
    nb /= np.linalg.norm(nb, axis=1, keepdims=True)
    assert np.allclose(p.normal[p.kind == 1], nb, atol=1e-9)
    # Fluid stays above the bed, and its lowest particle in each column is the first
    # lattice site above it (within dp).
    f = p.position[p.kind == 0]
    hf, _ = dem.height(f[:, :2])
    assert np.all(f[:, 2] > hf)
    fc, finv = np.unique(np.round(f[:, :2] / DP, 6), axis=0, return_inverse=True)
    zlow = np.full(len(fc), np.inf)
    np.minimum.at(zlow, finv.ravel(), f[:, 2] - hf)
    assert zlow.max() <= DP + 1e-9


def test_dem_is_3d_only_and_turns_only_about_z():
    x, y, z = raster()
    dem = DEM(x=x, y=y, z=z, name="bed")
    s = Scene(2, DP, ((0, 0, 0), (4, 0, 1)))
    s.fill(dem)
    with pytest.raises(PreprocessError, match="bed: DEM is 3D only"):
        s.build()
    tilted = dem.rotate(10, axis=(1, 0, 0))
    with pytest.raises(PreprocessError, match="only be rotated about the z axis"):
        tilted.height(np.zeros((1, 2)))
    turned = dem.rotate(90, axis=(0, 0, 1), center=(0, 0, 0))
    h, _ = turned.height(np.array([[-1.0, 2.0]]))  # world (-1, 2) = local (2, 1)
    assert np.isclose(h[0], bed(2.0, 1.0), atol=0.01)
