"""Inside tests for meshes: analytic shapes, exact vertex/edge hits, real-file quirks."""

import numpy as np
import pytest
from hydrosph.preprocess import Mesh, PreprocessError, Scene, inside_mesh
from hydrosph.preprocess.inside import merge_vertices
from hypothesis import given, settings
from hypothesis import strategies as st

from .conftest import box_mesh, icosphere_mesh


def lattice(dp, n, origin=0.0):
    g = origin + (np.arange(-n, n) + 0.5) * dp
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


def test_icosphere_against_the_sphere():
    """Random points against the analytic sphere. The mesh lies between the sphere and the
    smallest distance of a face plane from the centre; points outside that band must be
    classified exactly, points inside it only the mesh can decide."""
    v, f = icosphere_mesh(1.0, subdivisions=4)
    m = Mesh(vertices=v, faces=f)
    rng = np.random.default_rng(0)
    p = rng.uniform(-1.3, 1.3, size=(300_000, 3))
    r = np.linalg.norm(p, axis=1)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    plane = np.abs(np.einsum("ij,ij->i", n / np.linalg.norm(n, axis=1, keepdims=True), v[f[:, 0]]))
    ok = (r < plane.min() - 1e-9) | (r > np.linalg.norm(v, axis=1).max() + 1e-9)
    got = m.contains(p, 3, 0.01)
    assert np.array_equal(got[ok], (r < 1.0)[ok])


def _octahedron(r):
    v = np.array([[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r]], float)
    f = np.array(
        [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
    )
    return v, f


def test_octahedron_rays_through_vertices_and_edges():
    """Columns at x = 0 and y = 0 pass exactly through the apexes (fans of 4), along the
    edges, and graze the equator's silhouette vertices. |x|+|y|+|z| < r is exact."""
    dp, r = 0.125, 1.0
    v, f = _octahedron(r)
    g = np.arange(-10, 11) * dp  # includes 0 and +-r: rays hit vertices exactly
    p = np.stack(np.meshgrid(g, g, g + dp / 4, indexing="ij"), -1).reshape(-1, 3)
    l1 = np.abs(p).sum(axis=1)
    on_surface = np.isclose(l1, r, rtol=0, atol=1e-12)
    got = inside_mesh(v, f, p)
    assert np.array_equal(got[~on_surface], (l1 < r)[~on_surface])


def test_zero_area_triangle_and_t_junction_fix():
    """A mid-edge vertex joined by a zero-area triangle (how T-junctions are often patched)
    keeps the mesh watertight and must not change any answer."""
    dp, r = 0.125, 1.0
    v, f = _octahedron(r)
    m_idx = len(v)
    v = np.vstack([v, [0.5 * r, 0.5 * r, 0.0]])  # midpoint of edge 0-2 (on the equator)
    # Face [0, 2, 4] becomes [0, m, 4] + [m, 2, 4]; [2, 0, 5] stays; [0, 2, m] is degenerate.
    f = np.vstack([f[1:], [[0, m_idx, 4], [m_idx, 2, 4], [0, 2, m_idx]]])
    mesh = Mesh(vertices=v, faces=f)
    g = np.arange(-10, 11) * dp
    p = np.stack(np.meshgrid(g, g, g + dp / 4, indexing="ij"), -1).reshape(-1, 3)
    l1 = np.abs(p).sum(axis=1)
    on = np.isclose(l1, r, atol=1e-12)
    assert np.array_equal(mesh.contains(p, 3, dp)[~on], (l1 < r)[~on])


def _tilted_block(dp, n):
    """A block with a flat bottom and a tilted flat top, both triangulated on a grid whose
    inner nodes are exactly lattice columns (i + 1/2) dp: every column through the block
    hits vertices or edges of both faces. Sides at multiples of dp (no column on them)."""
    nodes = np.concatenate([[0.0], (np.arange(n) + 0.5) * dp, [n * dp]])
    X, Y = np.meshgrid(nodes, nodes, indexing="ij")
    k = len(nodes)

    def top(x, y):
        return 1.0 + 0.25 * x - 0.125 * y

    idx = np.arange(k * k).reshape(k, k)
    quads = [
        (idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1])
        for i in range(k - 1)
        for j in range(k - 1)
    ]
    tris_top, tris_bot = [], []
    for q, (a, b, c, d) in enumerate(quads):
        # Alternate the diagonal: both fans of 4 and of 8 triangles occur at vertices.
        t = [(a, b, c), (a, c, d)] if q % 2 else [(a, b, d), (b, c, d)]
        tris_top += t
        tris_bot += [(x, z, y) for x, y, z in t]  # reversed: outward = down
    pts_top = np.column_stack([X.ravel(), Y.ravel(), top(X.ravel(), Y.ravel())])
    pts_bot = np.column_stack([X.ravel(), Y.ravel(), np.zeros(k * k)])
    v = np.vstack([pts_top, pts_bot])
    f = [*tris_top, *[(a + k * k, b + k * k, c + k * k) for a, b, c in tris_bot]]
    # Side walls between the top and bottom outlines.
    ring = (
        [idx[i, 0] for i in range(k)]
        + [idx[k - 1, j] for j in range(1, k)]
        + [idx[i, k - 1] for i in range(k - 2, -1, -1)]
        + [idx[0, j] for j in range(k - 2, 0, -1)]
    )
    for s in range(len(ring)):
        a, b = ring[s], ring[(s + 1) % len(ring)]
        f += [(a, b + k * k, b), (a, a + k * k, b + k * k)]
    return v, np.array(f), top


@pytest.mark.parametrize("fmt", ["stl", "ply", "obj", "vtk", "vtu"])
def test_real_file_with_exact_vertex_hits(tmp_path, fmt):
    """Written with meshio (STL: every triangle with its own vertex copies, float32) and
    read back through Mesh(path); dp = 1/8 is exact in float32, so the rays still hit the
    vertices exactly."""
    import meshio

    dp, n = 0.125, 8
    v, f, top = _tilted_block(dp, n)
    path = tmp_path / f"block.{fmt}"
    if fmt == "stl":
        tri = v[f].reshape(-1, 3)
        meshio.write(
            path, meshio.Mesh(tri, [("triangle", np.arange(len(tri)).reshape(-1, 3))]), binary=True
        )
    else:
        meshio.write(path, meshio.Mesh(v, [("triangle", f)]))
    m = Mesh(path)
    g = (np.arange(-2, n + 2) + 0.5) * dp
    zs = np.arange(-4, 14) * dp + dp / 3
    p = np.stack(np.meshgrid(g, g, zs, indexing="ij"), -1).reshape(-1, 3)
    inside_xy = np.all((p[:, :2] > 0) & (p[:, :2] < n * dp), axis=1)
    expect = inside_xy & (p[:, 2] > 0) & (p[:, 2] < top(p[:, 0], p[:, 1]))
    on = np.isclose(p[:, 2], top(p[:, 0], p[:, 1]), atol=1e-9)
    assert np.array_equal(m.contains(p, 3, dp)[~on], expect[~on])


def test_transformed_mesh_matches_transformed_box():
    v, f = box_mesh((0, 0, 0), (0.6, 0.4, 0.2))
    m = Mesh(vertices=v, faces=f).rotate(30, axis=(0, 0, 1), center=(0, 0, 0)).translate(0.1)
    p = np.random.default_rng(3).uniform(-0.5, 0.9, size=(100_000, 3))
    c, s = np.cos(np.deg2rad(-30)), np.sin(np.deg2rad(-30))
    q = p - [0.1, 0, 0]
    local = np.column_stack([c * q[:, 0] - s * q[:, 1], s * q[:, 0] + c * q[:, 1], q[:, 2]])
    expect = np.all((local > 0) & (local < [0.6, 0.4, 0.2]), axis=1)
    assert np.array_equal(m.contains(p, 3, 0.01), expect)


def test_open_mesh_is_refused_with_count_and_place():
    v, f = box_mesh((0, 0, 0), (1, 1, 1))
    with pytest.raises(PreprocessError) as e:
        Mesh(vertices=v, faces=f[1:], name="lock")
    msg = str(e.value)
    assert msg.startswith("lock:") and "3 open edge(s)" in msg and "not watertight" in msg


def test_unreadable_mesh(tmp_path):
    bad = tmp_path / "hull.stl"
    bad.write_bytes(b"this is not an stl file at all")
    with pytest.raises(PreprocessError, match="cannot read mesh file"):
        Mesh(bad)
    with pytest.raises(PreprocessError, match="does not exist"):
        Mesh(tmp_path / "missing.stl")


def test_merge_vertices_drops_collapsed_faces():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]], float)
    f = np.array([[0, 1, 2], [0, 3, 1]])
    mv, mf = merge_vertices(v, f)
    assert len(mv) == 3 and len(mf) == 1


def test_mesh_boundary_layers_and_fill():
    """A box given as a mesh gives the same fluid as the analytic Box, and the outward
    layers cut by the exact Euclidean distance to the box (a mesh has no notion of sharp
    layer corners), with the same normals (to 1e-6: exact distances on both sides)."""
    from hydrosph.preprocess import Box

    dp = 0.05
    v, f = box_mesh((0, 0, 0), (0.5, 0.4, 0.3))
    mesh, box = Mesh(vertices=v, faces=f), Box((0, 0, 0), (0.5, 0.4, 0.3))
    s = Scene(3, dp, ((-0.2, -0.2, -0.2), (0.7, 0.6, 0.5)))
    s.fill(mesh)
    s.boundary(mesh, layers=2)
    p = s.build()
    assert np.count_nonzero(p.kind == 0) == 10 * 8 * 6
    b = p.kind == 1
    g = (np.arange(-6, 16) + 0.5) * dp
    sites = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    d = box.signed_distance(sites, 3, dp)
    expect = sites[(d > 0) & (d <= 2 * dp + 1e-12)]
    key = lambda a: np.round(a / dp, 6)  # noqa: E731
    assert np.array_equal(np.unique(key(p.position[b]), axis=0), np.unique(key(expect), axis=0))
    assert np.allclose(p.normal[b], -box.normals(p.position[b], 3, dp), atol=1e-6)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(5, 60))
def test_random_convex_hulls_with_rays_through_their_vertices(seed, n):
    """Property: for the convex hull of random points (faces as scipy orders them, no
    consistent orientation) parity agrees with the hull's half-space test, including on
    columns through the hull's own vertices, away from the surface (1e-9)."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3))
    hull = ConvexHull(pts)
    v, f = pts, hull.simplices
    q = rng.uniform(-2.5, 2.5, size=(2000, 3))
    cols = pts[hull.vertices][rng.integers(0, len(hull.vertices), 500)]
    q = np.vstack([q, np.column_stack([cols[:, :2], rng.uniform(-2.5, 2.5, 500)])])
    plane = q @ hull.equations[:, :3].T + hull.equations[:, 3]
    expect = np.all(plane < 0, axis=1)
    far = np.min(np.abs(plane), axis=1) > 1e-9
    got = inside_mesh(v, f, q)
    assert np.array_equal(got[far], expect[far])


def _merge(*meshes):
    vs, fs, off = [], [], 0
    for v, f in meshes:
        vs.append(v)
        fs.append(f + off)
        off += len(v)
    return np.vstack(vs), np.vstack(fs)


def test_thin_part_of_a_thick_mesh_is_found():
    """A thick block carrying a thin fin (two watertight shells in one file, as exported
    assemblies often are): the fin is 0.04 m = 2 dp thick, 3 inward layers need 3 dp."""
    dp = 0.02
    block = box_mesh((0, 0, 0), (0.4, 0.4, 0.4))
    fin = box_mesh((0.1, 0.18, 0.4), (0.3, 0.22, 0.8))
    v, f = _merge(block, fin)
    s = Scene(3, dp, ((-0.1, -0.1, -0.1), (0.5, 0.5, 0.9)))
    s.boundary(Mesh(vertices=v, faces=f, name="pier"), layers=3, direction="inward")
    with pytest.raises(PreprocessError, match=r"pier: has a part thinner than 3 inward"):
        s.build()
    # The block alone (corners included) passes.
    s = Scene(3, dp, ((-0.1, -0.1, -0.1), (0.5, 0.5, 0.9)))
    s.boundary(Mesh(vertices=block[0], faces=block[1], name="block"), layers=3, direction="inward")
    s.build()
