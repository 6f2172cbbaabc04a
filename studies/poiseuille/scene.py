"""Poiseuille channel: fluid between two plates, periodic along x.

``build_scene(p)``: ``p.<name>`` for the parameters of study.yaml (SI units), ``p.dp``.
The domain's x extent is exactly the period (``physics.periodic`` = x); the plates are
layers below z = 0 and above z = d, and span the whole period.
"""

from hydrosph.preprocess import Box, Scene


def build_scene(p):
    d, Lx = p.channel_width, p.channel_length
    n = p.boundary_layers
    pad = (n + 1) * p.dp
    scene = Scene(
        dimension=2,
        dp=p.dp,
        domain=((0.0, -1.0, -pad), (Lx, 1.0, d + pad)),
        title=f"Poiseuille channel d = {p.channel_width:g} m, dp = {p.dp:g} m",
    )
    scene.boundary(Box((0.0, -1.0, -n * p.dp), (Lx, 1.0, 0.0), name="bottom"), layers=n,
                   direction="inward")  # fmt: skip
    scene.boundary(Box((0.0, -1.0, d), (Lx, 1.0, d + n * p.dp), name="top"), layers=n,
                   direction="inward")  # fmt: skip
    scene.fill(Box((0.0, -1.0, 0.0), (Lx, 1.0, d), name="fluid"))
    return scene
