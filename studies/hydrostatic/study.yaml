# Hydrostatic tank: water at rest in a 2D tank; the pressure should settle to
# p = rho0 |g| (H - z) and the free surface stay at H. Analytic, for convergence in dp.
title: "Hydrostatic tank (2D, analytic pressure p = rho0 g (H - z))"
description: >
  Water of depth H at rest in a closed-bottom 2D tank W wide; released from a uniform
  density (rho0 everywhere), it settles to the hydrostatic pressure under gravity.
validates: >
  After the settling time the pressure at the probes P10, P25, P40 (z = 0.1, 0.25,
  0.4 m) against rho0 |g| (H - z), the level at gauge G against H, and mass
  conservation; the sweep over dp gives the order of convergence.
dimension: 2

parameters:
  water_depth: {default: 0.5, units: m, bounds: [0.1, 5.0], doc: "water depth H"}
  tank_width: {default: 0.5, units: m, bounds: [0.1, 5.0], doc: "tank width W (x)"}
  tank_height:
    default: 0.7
    units: m
    bounds: [0.2, 6.0]
    doc: "wall height (open roof), above the water so that nothing spills"
  boundary_layers:
    type: int
    default: 3
    doc: "layers of dynamic boundary particles (>= kernel support 2h/dp = 2.6)"

physics:
  dp: 0.0125             # m, H/40 (profiles override)
  hfac: 1.3
  kernel: wendland_c2
  rho0: 1000.0           # kg/m3
  c0_factor: 20          # c0 = 20 sqrt(|g| H) = 44 m/s
  depth_ref: water_depth
  gravity: [0.0, 0.0, -9.81]
  viscosity: artificial
  alpha: 0.1             # damps the settling oscillation (report: 0.01-0.1)
  density_diffusion: molteni_colagrossi2009
  delta: 0.1
  boundary: dbc
  integrator: predictor_corrector

time:
  end: 2.0               # s; several acoustic periods H/c0 and gravity waves damped
  output_interval: 0.5
  probe_interval: 0.01

probes:
  gauges:
    G: {x: 0.25, z_min: 0.0, z_max: 0.7}
  points:
    P10: [0.25, 0.0, 0.10]
    P25: [0.25, 0.0, 0.25]
    P40: [0.25, 0.0, 0.40]

# No lab_data.comparisons: hydrosph.validation has no analytic reference for this case
# yet (its comparisons load lab data sets), so the runs end with probes.nc and
# metrics.json without comparisons, and there is no report.

sweep:
  grid:
    physics.dp: [0.025, 0.0125, 0.00625]    # H/20, H/40, H/80

profiles:
  quick:
    note: "Quick profile: dp = H/20 = 25 mm (about 400 water particles), 1 s, CPU."
    backend: cpu
    physics: {dp: 0.025}
    time: {end: 1.0}
    sweep:
      grid:
        physics.dp: [0.05, 0.025]
  full:
    note: "Full profile: dp = H/80 = 6.25 mm, 2 s."
    backend: auto
    physics: {dp: 0.00625}
