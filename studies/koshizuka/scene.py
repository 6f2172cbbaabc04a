"""Koshizuka & Oka 1996 2D dam break: an open tank and the water column at its left wall.

``build_scene(p)``: ``p.<name>`` for the parameters of study.yaml (SI units), ``p.dp``.
The workflow writes case.h5 with the study's physics; the front is measured on the
frames by hydrosph.validation, so no probe is needed here.
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    L, H = p.tank_length, p.tank_height
    n = p.boundary_layers
    pad = (n + 1) * p.dp
    scene = Scene(
        dimension=2,
        dp=p.dp,
        domain=((-pad, -1.0, -pad), (L + pad, 1.0, H + pad)),
        title=f"Koshizuka & Oka 1996 dam break, dp = {p.dp:g} m",
    )
    # Floor and walls as layers outside the tank; the roof layers are punched out. In 2D
    # the boxes are cut at y = 0, so their y extent only has to contain 0.
    scene.boundary(Box((0.0, -1.0, 0.0), (L, 1.0, H), name="tank"), layers=n)
    scene.punch(Box((-pad, -1.0, H), (L + pad, 1.0, H + pad), name="roof"), only="tank")
    scene.fill(Box((0.0, -1.0, 0.0), (p.column_width, 1.0, p.column_height), name="column"))
    return scene
