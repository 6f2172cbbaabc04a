# Koshizuka & Oka 1996: 2D dam break, surge-front position against the experiment.
# Geometry: a column L wide and 2L high at the left wall of a tank 4L long (the
# experiment's L = 0.146 m); the front is measured from the left wall (x = 0).
# Coordinates: 2D in the x-z plane, z up. Bare numbers are SI; "2 cm" also works.
title: "Koshizuka & Oka 1996: 2D dam-break surge front"
description: >
  A water column of width L = 0.146 m and height 2L collapses at t = 0 in a 2D tank 4L
  long; the surge runs along the floor to the far wall.
validates: >
  The surge-front position Z = x_front / L against T = t sqrt(2 g / L) of the experiment
  (Koshizuka & Oka 1996, PySPH digitization), until the front reaches the far wall at
  Z = 4; the sweep shows its convergence in dp.
dimension: 2

parameters:
  column_width: {default: 0.146, units: m, bounds: [0.05, 2.0], doc: "column width L"}
  column_height: {default: 0.292, units: m, bounds: [0.05, 4.0], doc: "column height (2L)"}
  tank_length: {default: 0.584, units: m, bounds: [0.2, 10.0], doc: "tank length (4L)"}
  tank_height:
    default: 0.438
    units: m
    bounds: [0.1, 6.0]
    doc: "wall height (3L, as the DualSPHysics validation case); open roof"
  boundary_layers:
    type: int
    default: 3
    doc: "layers of dynamic boundary particles (>= kernel support 2h/dp = 2.6)"

physics:
  dp: 0.00292            # m, L/50 (profiles override)
  hfac: 1.3              # h = hfac * dp
  kernel: wendland_c2
  rho0: 1000.0           # kg/m3
  c0_factor: 20          # c0 = c0_factor sqrt(|g| column_height) = 34 m/s (10x the surge)
  depth_ref: column_height
  gravity: [0.0, 0.0, -9.81]  # m/s2
  viscosity: artificial
  alpha: 0.02
  density_diffusion: molteni_colagrossi2009
  delta: 0.1
  boundary: dbc
  integrator: predictor_corrector

time:
  end: 0.4               # s; the front reaches the far wall (Z = 4) at about t = 0.26 s
  output_interval: 0.01  # s; the front is measured on the frames
  probe_interval: 0.005  # s

lab_data:
  files:
    experiment: data:digitized_dambreak/koshizuka_oka1996_exp_front.csv
    provenance: data:digitized_dambreak/PROVENANCE.txt
  comparisons:
    - name: front
      sim: {quantity: front, origin: 0.0, column_width: 0.146}
      lab: {dataset: koshizuka_oka1996, args: {source: pysph}}

report:
  error_metric: front.rmse

sweep:
  grid:
    physics.dp: [0.00584, 0.00292, 0.00146]   # L/25, L/50, L/100
    physics.c0_factor: [10, 20]

profiles:
  quick:
    note: >
      Quick profile: dp = L/25 = 5.84 mm (about 1 250 water particles), c0_factor 15,
      0.3 s (the front reaches the far wall by then), on 2 CPU cores in under a minute.
    backend: cpu
    physics: {dp: 0.00584, c0_factor: 15}
    time: {end: 0.3}
    sweep:
      grid:
        physics.dp: [0.0073, 0.00584]        # L/20, L/25
  full:
    note: "Full profile: dp = L/100 = 1.46 mm (about 20 000 water particles)."
    backend: auto
    physics: {dp: 0.00146}
