"""punch, hidden geometries, fill options, and how operations combine."""

import numpy as np
import pytest
from hydrosph.preprocess import Box, Cylinder, PreprocessError, Scene

DP = 0.05
DOMAIN = ((-0.2, -0.2, -0.2), (1.2, 1.2, 1.2))


def test_punch_opens_a_wall_and_only_that_wall():
    s = Scene(3, DP, DOMAIN)
    s.boundary(Box((0, 0, 0), (1, 1, 1), name="tank"), layers=3)
    s.boundary(Box((0.4, 0.4, 0), (0.6, 0.6, 0.2), name="block"), layers=2, direction="inward")
    # A culvert through the x = 1 wall, 0.3 x 0.2 m, hidden geometry reaching through it.
    culvert = Box((0.9, 0.35, 0.1), (1.2, 0.65, 0.3), name="culvert")
    s.punch(culvert, only="tank")
    p = s.build()
    inside = culvert.contains(p.position, 3, DP)
    assert not np.any(inside & (p.source == 0))
    n_open = round(0.15 / DP) * round(0.3 / DP) * round(0.2 / DP)  # 3 layers x 6 x 4 sites
    s2 = Scene(3, DP, DOMAIN)
    s2.boundary(Box((0, 0, 0), (1, 1, 1), name="tank"), layers=3)
    assert np.count_nonzero(s2.build().kind == 1) - np.count_nonzero(p.source == 0) == n_open
    with pytest.raises(PreprocessError, match="only= names no boundary so far: lid"):
        s.punch(culvert, only=["lid"])


def test_fill_velocity_and_overlapping_fills():
    s = Scene(3, DP, DOMAIN)
    s.fill(Box((0, 0, 0), (0.5, 1, 0.5), name="a"), velocity=(0.1, 0, 0))
    s.fill(Box((0.25, 0, 0), (1.0, 1, 0.5), name="b"))  # overlaps a: no duplicates
    p = s.build()
    assert len(p) == 20 * 20 * 10
    assert len(np.unique(np.round(p.position / DP, 6), axis=0)) == len(p)
    a = p.source == 0
    assert np.all(p.velocity[a] == (0.1, 0, 0)) and np.all(p.velocity[~a] == 0)
    assert np.count_nonzero(a) == 10 * 20 * 10  # the first fill keeps the shared sites


def test_unfill_within_a_distance():
    s = Scene(3, DP, DOMAIN)
    s.fill(Box((0, 0, 0), (1, 1, 1)))
    pile = Cylinder((0.5, 0.5, 0.5), 0.1, 2.0, axis=(0, 0, 1), name="pile")
    s.unfill(pile, distance=0.1)
    p = s.build()
    r = np.hypot(p.position[:, 0] - 0.5, p.position[:, 1] - 0.5)
    assert r.min() > 0.2
    # Nothing farther than 0.2 m from the axis is removed.
    s2 = Scene(3, DP, DOMAIN)
    s2.fill(Box((0, 0, 0), (1, 1, 1)))
    q = s2.build().position
    assert len(p) == np.count_nonzero(np.hypot(q[:, 0] - 0.5, q[:, 1] - 0.5) > 0.2)


def test_staggered_fill_next_to_lattice_walls():
    """A staggered fill in a lattice-cut tank: the shifted layers keep more than dp/2
    from the wall particles, so the overlap check passes."""
    s = Scene(3, DP, DOMAIN)
    s.boundary(Box((0, 0, 0), (1, 1, 1)), layers=3)
    s.fill(Box((0, 0, 0), (1, 1, 0.5)), lattice="staggered")
    p = s.build()
    from scipy.spatial import cKDTree

    d, _ = cKDTree(p.position[p.kind == 1]).query(p.position[p.kind == 0])
    assert d.min() >= 0.5 * DP


def test_layers_punched_away_may_lie_outside_the_domain():
    """An open tank: the roof layers are above the domain but punched, so the scene
    builds; without the punch the tank reaches outside the domain."""
    dom = ((-0.2, -0.2, -0.2), (1.2, 1.2, 1.0))
    s = Scene(3, DP, dom)
    s.boundary(Box((0, 0, 0), (1, 1, 1), name="tank"), layers=3)
    with pytest.raises(PreprocessError, match="tank: boundary reaches outside the domain"):
        s.build()
    s.punch(Box((-0.2, -0.2, 1.0), (1.2, 1.2, 1.2), name="roof"), only="tank")
    p = s.build()
    assert p.position[:, 2].max() < 1.0
