"""Lobovsky et al. 2014 dam break: open tank, water column at the upstream wall.

``build_scene(p)``: ``p.<name>`` for the parameters of study.yaml (SI units), ``p.dp``,
``p.dimension`` (2: the x-z section at y = 0; 3: the 0.15 m wide tank centred on y = 0,
so that the sensors of study.yaml sit on its centre line in both).
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    L, H = p.tank_length, p.tank_height
    n = p.boundary_layers
    pad = (n + 1) * p.dp
    half = 0.5 * p.tank_width if p.dimension == 3 else 1.0  # 2D: any y extent holding 0
    ypad = pad if p.dimension == 3 else 0.0
    scene = Scene(
        dimension=p.dimension,
        dp=p.dp,
        domain=((-pad, -half - ypad, -pad), (L + pad, half + ypad, H + pad)),
        title=f"Lobovsky 2014 dam break H = {p.water_depth:g} m, dp = {p.dp:g} m",
    )
    scene.boundary(Box((0.0, -half, 0.0), (L, half, H), name="tank"), layers=n)
    scene.punch(
        Box((-pad, -half - ypad, H), (L + pad, half + ypad, H + pad), name="roof"), only="tank"
    )
    scene.fill(Box((0.0, -half, 0.0), (p.column_length, half, p.water_depth), name="column"))
    return scene
