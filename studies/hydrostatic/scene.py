"""Hydrostatic tank: an open 2D tank with water of depth H at rest.

``build_scene(p)``: ``p.<name>`` for the parameters of study.yaml (SI units), ``p.dp``.
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    W, Ht = p.tank_width, p.tank_height
    n = p.boundary_layers
    pad = (n + 1) * p.dp
    scene = Scene(
        dimension=2,
        dp=p.dp,
        domain=((-pad, -1.0, -pad), (W + pad, 1.0, Ht + pad)),
        title=f"hydrostatic tank H = {p.water_depth:g} m, dp = {p.dp:g} m",
    )
    scene.boundary(Box((0.0, -1.0, 0.0), (W, 1.0, Ht), name="tank"), layers=n)
    scene.punch(Box((-pad, -1.0, Ht), (W + pad, 1.0, Ht + pad), name="roof"), only="tank")
    scene.fill(Box((0.0, -1.0, 0.0), (W, 1.0, p.water_depth), name="water"))
    return scene
