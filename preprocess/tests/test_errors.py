"""Bad input: one clear message naming the object, exit status 2, no case.h5 left."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hydrosph.preprocess import DEM, Box, Cylinder, Mesh, PreprocessError, Scene, Sphere

from .conftest import PHYSICS, box_mesh

DOMAIN = ((-0.2, -0.2, -0.2), (1.2, 1.2, 1.2))


@pytest.mark.parametrize("dp", [0.0, -0.01, float("nan"), "big"])
def test_dp_must_be_positive(dp):
    with pytest.raises(PreprocessError, match="Scene: dp must be a positive number"):
        Scene(3, dp, DOMAIN)


def test_geometry_outside_the_domain():
    s = Scene(3, 0.05, DOMAIN)
    s.fill(Box((0, 0, 0), (1.5, 1, 1), name="water"))
    with pytest.raises(PreprocessError, match="water: fill reaches outside the domain"):
        s.build()
    s = Scene(3, 0.05, DOMAIN)
    s.boundary(Box((0, 0, 0), (1.0, 1, 1), name="tank"), layers=5)  # 5 dp = 0.25 > 0.2
    with pytest.raises(PreprocessError, match="tank: boundary reaches outside the domain"):
        s.build()


def test_fluid_overlapping_boundary_without_unfill():
    s = Scene(3, 0.05, DOMAIN)
    s.fill(Box((0, 0, 0), (1, 1, 1), name="water"))
    s.boundary(Box((0.4, 0.4, 0.0), (0.6, 0.6, 0.3), name="pier"), layers=3, direction="inward")
    with pytest.raises(PreprocessError, match="water: fluid overlaps boundary 'pier'"):
        s.build()
    s.unfill(Box((0.4, 0.4, 0.0), (0.6, 0.6, 0.3)))  # hidden geometry
    s.build()


def test_feature_thinner_than_the_layers():
    s = Scene(3, 0.02, DOMAIN)
    s.boundary(Box((0.5, 0, 0), (0.53, 1, 1), name="baffle"), layers=3, direction="inward")
    with pytest.raises(
        PreprocessError,
        match=r"baffle: is 0.03 m thin \(1.50 dp\) but 3 "
        "inward boundary layers need",
    ):
        s.build()
    s = Scene(3, 0.02, DOMAIN)
    s.fill(Cylinder((0.5, 0.5, 0.5), 0.005, 0.5, name="thread"))
    with pytest.raises(PreprocessError, match="thread: is 0.01 m thin, less than dp"):
        s.build()


def test_option_errors_name_the_object():
    s = Scene(3, 0.05, DOMAIN)
    b = Box((0, 0, 0), (1, 1, 1), name="tank")
    with pytest.raises(PreprocessError, match="tank: direction must be"):
        s.boundary(b, direction="sideways")
    with pytest.raises(PreprocessError, match="tank: layers must be a positive integer"):
        s.boundary(b, layers=0)
    with pytest.raises(PreprocessError, match="tank: Box takes only a uniform scale"):
        b.scale((1, 2, 1))
    with pytest.raises(PreprocessError, match="surface layers exist for Sphere"):
        s.boundary(b, method="surface")
    with pytest.raises(PreprocessError, match="H1: position .* outside the domain"):
        s.gauge("H1", 5.0, 0.5, z_min=0, z_max=1)


def test_2d_scene_rejects_out_of_plane_turns():
    s = Scene(2, 0.05, ((-1, 0, -1), (1, 0, 1)))
    s.fill(Sphere((0, 0, 0), 0.3, name="ball").rotate(20, axis=(1, 0, 0)))
    with pytest.raises(PreprocessError, match="ball: in a 2D scene .* rotated about the y"):
        s.build()


SCENE_OK = """
from hydrosph.preprocess import Box, Scene

def build(params):
    s = Scene(3, params["dp"], ((-0.2, -0.2, -0.2), (1.2, 1.2, 1.2)))
    s.boundary(Box((0, 0, 0), (1, 1, 1), name="tank"), layers=3)
    s.fill(Box((0, 0, 0), (params["width"], 1, 0.5), name="water"))
    return s, params["physics"]
"""


def _cli(tmp_path, params):
    (tmp_path / "scene.py").write_text(SCENE_OK)
    (tmp_path / "params.json").write_text(json.dumps(params))
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrosph.preprocess",
            str(tmp_path / "scene.py"),
            "--params",
            str(tmp_path / "params.json"),
            "--out",
            str(tmp_path / "case.h5"),
            "--summary-json",
            str(tmp_path / "summary.json"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_cli_success_and_failure(tmp_path):
    r = _cli(tmp_path, {"dp": 0.05, "width": 0.5, "physics": PHYSICS})
    assert r.returncode == 0, r.stderr
    assert "particles:" in r.stdout and (tmp_path / "case.h5").exists()
    assert json.loads((tmp_path / "summary.json").read_text())["fluid"] == 10 * 20 * 10
    (tmp_path / "case.h5").unlink()
    (tmp_path / "summary.json").unlink()
    r = _cli(tmp_path, {"dp": 0.05, "width": 1.6, "physics": PHYSICS})
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]  # one line
    assert "water: fill reaches outside the domain" in r.stderr
    assert not (tmp_path / "case.h5").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.json", "scene.py"]


def test_cli_non_watertight_mesh(tmp_path):
    import meshio

    v, f = box_mesh((0, 0, 0), (0.5, 0.5, 0.5))
    meshio.write(tmp_path / "hull.stl", meshio.Mesh(v, [("triangle", f[:-1])]))
    scene = f"""
from hydrosph.preprocess import Mesh, Scene
def build(params):
    s = Scene(3, 0.05, ((-1, -1, -1), (1, 1, 1)))
    s.fill(Mesh({str(tmp_path / "hull.stl")!r}))
    return s, {PHYSICS!r}
"""
    (tmp_path / "scene.py").write_text(scene)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrosph.preprocess",
            str(tmp_path / "scene.py"),
            "--out",
            str(tmp_path / "case.h5"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert "hull.stl: mesh is not watertight: 3 open edge(s)" in r.stderr
    assert not (tmp_path / "case.h5").exists()


def test_mesh_arrays_validated():
    with pytest.raises(PreprocessError, match="faces refer to vertices that do not exist"):
        Mesh(vertices=np.zeros((3, 3)), faces=[[0, 1, 5]], name="m")


def test_cli_on_the_spheric2_example(tmp_path):
    """The example scene file through the CLI; the written case passes read_case_file."""
    import pathlib

    from hydrosph.preprocess import read_case_file

    example = pathlib.Path(__file__).resolve().parents[1] / "examples" / "spheric2.py"
    (tmp_path / "params.json").write_text(json.dumps({"dp": 0.04}))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrosph.preprocess",
            str(example),
            "--params",
            str(tmp_path / "params.json"),
            "--out",
            str(tmp_path / "case.h5"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    c = read_case_file(tmp_path / "case.h5")
    assert c.probes.gauge_names == ["H1", "H2", "H3", "H4"]
    assert len(c.probes.point_names) == 8 and c.probes.force_groups == [1]
    assert np.isclose(c.config["c0"], 20 * np.sqrt(9.81 * 0.55))


def test_thin_part_of_a_polygon_and_a_prism():
    """An L-shaped weir whose crest arm is 0.03 m = 1.5 dp thick: 3 inward layers need
    3 dp there. The thick part alone passes."""
    from hydrosph.preprocess import Polygon, Prism

    thin_l = [(0.0, 0.0), (0.6, 0.0), (0.6, 0.4), (0.57, 0.4), (0.57, 0.2), (0.0, 0.2)]
    thick = [(0.0, 0.0), (0.6, 0.0), (0.6, 0.2), (0.0, 0.2)]
    for shape, dim in ((Polygon, 2), (Prism, 3)):
        kw = {} if shape is Polygon else {"axis": "y", "extent": (0.0, 0.4)}
        for outline, bad in ((thin_l, True), (thick, False)):
            s = Scene(dim, 0.02, DOMAIN)
            s.boundary(shape(outline, name="weir", **kw), layers=3, direction="inward")
            if bad:
                with pytest.raises(PreprocessError, match="weir: has a part thinner than 3"):
                    s.build()
            else:
                s.build()


def test_missing_mesh_or_dem_names_the_folder_of_a_relative_name(tmp_path, monkeypatch):
    # 'weir.stl' does not exist" left open where it was looked for (scene.py is run from
    # another folder than the one its author had in mind)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(PreprocessError, match=f"'weir.stl' \\(looked for in {tmp_path}\\)"):
        Mesh("weir.stl")
    with pytest.raises(PreprocessError, match=f"'bed.asc' \\(looked for in {tmp_path}\\)"):
        DEM("bed.asc")
    with pytest.raises(PreprocessError, match=f"mesh file '{tmp_path}/x.stl' does not exist$"):
        Mesh(tmp_path / "x.stl")
