"""SPHERIC Test 2 scene: tank, water column, box (parameters in study.yaml).

``build_scene(p)`` gets the resolved parameters: ``p.<name>`` for those declared in
study.yaml (SI units), ``p.dp``, ``p.dimension``. The probes are added by the workflow
from study.yaml.
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    L, W, Ht = p.tank_length, p.tank_width, p.tank_height
    pad = (p.boundary_layers + 1) * p.dp  # room for the wall layers outside the tank
    scene = Scene(
        dimension=3,
        dp=p.dp,
        domain=((-pad, -pad, -pad), (L + pad, W + pad, Ht + pad)),
    )
    tank = Box((0.0, 0.0, 0.0), (L, W, Ht), name="tank")
    # Walls: boundary layers outside the tank's floor and side walls (open roof).
    scene.boundary(tank, layers=p.boundary_layers, side="outside", open_faces=("z+",))
    # The obstacle (group 1, so that a force probe can sum over it).
    y0 = 0.5 * (W - p.box_width)
    box = Box(
        (p.box_x0, y0, 0.0),
        (p.box_x0 + p.box_length, y0 + p.box_width, p.box_height),
        name="box",
    )
    scene.boundary(box, layers=p.boundary_layers, side="inside", group=1)
    column = Box((L - p.column_length, 0.0, 0.0), (L, W, p.water_depth), name="column")
    scene.fill(column)
    return scene
