"""SPHERIC Test 2 scene: tank with an open roof, the water column, the box.

``build_scene(p)`` gets the resolved parameters of study.yaml: ``p.<name>`` for each
declared parameter (SI units), ``p.dp`` and ``p.dimension``. The workflow adds the probes
of study.yaml to the returned scene and writes case.h5 with the study's physics.
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    L, W, Ht = p.tank_length, p.tank_width, p.tank_height
    n = p.boundary_layers
    pad = (n + 1) * p.dp  # room for the wall layers outside the tank
    scene = Scene(
        dimension=3,
        dp=p.dp,
        domain=((-pad, -pad, -pad), (L + pad, W + pad, Ht + pad)),
        title=f"SPHERIC Test 2 dam break, dp = {p.dp:g} m",
    )
    # Floor and side walls: layers outside the tank box; the roof layers are punched out.
    scene.boundary(Box((0.0, 0.0, 0.0), (L, W, Ht), name="tank"), layers=n)
    scene.punch(Box((-pad, -pad, Ht), (L + pad, W + pad, Ht + pad), name="roof"), only="tank")
    # The obstacle, centred across the tank: solid layers inward, group 1 for force probes.
    y0 = 0.5 * (W - p.box_width)
    box = Box(
        (p.box_x0, y0, 0.0), (p.box_x0 + p.box_length, y0 + p.box_width, p.box_height), name="box"
    )
    scene.boundary(box, layers=n, direction="inward", group=1)
    scene.fill(Box((L - p.column_length, 0.0, 0.0), (L, W, p.water_depth), name="column"))
    return scene
