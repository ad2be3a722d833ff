# The paper's single-scan experiment ("Comparison of distances", table 1, N = 10, H1) as a
# scenario: one frame, N = 10 targets uniform in [-20, 20]^2 m x [-40, 40]^2 m/s, each with a
# random rotated-diagonal process noise V (variances uniform in [0.001, 4] (m/s^2)^2, rotated
# by an angle uniform in [0, 2 pi)); the H1 sensor with P_D = 1, no clutter, and a random
# rotated-diagonal R per detection (variances uniform in [0.01, 12] m^2). The tracker starts
# one confirmed track per target from the truth (tracker.initial_tracks) with the steady-state
# P^- of the filter for the target's V and the R of its own detection (the DARE, the paper's
# equation (11)) and the predicted state truth + a draw from N(0, P^-); no gate (gate: 1), so
# that one scan is the paper's N x N assignment. `tracker compare` reports the paper's rate as
# own_track_rate (docs/scenarios.md, "Initial tracks"; docs/paper.md, the cells of
# `tracker paper`). paper_single_scan_h2.yaml is the same with H2.
name: paper_single_scan
description: The paper's single-scan experiment, table 1, N = 10, H1, steady-state P^-.
seed: 2024
timing: {frames: 1, dt: 1.0}
region: {x: [-20, 20], y: [-20, 20]}
targets:
  - group:
      count: 10
      box: {x: [-20, 20], y: [-20, 20], vx: [-40, 40], vy: [-40, 40]}
      motion: {V: {random: {variances: [0.001, 4]}}}
sensors:
  - name: sensor
    model: H1
    p_d: 1.0
    clutter: {rate: 0}
    noise:
      R: {random: {variances: [0.01, 12]}}
tracker:
  strategy: gnn-maha
  p_d: 1.0
  gate: 1.0
  motion: {q: 1.0}
  initial_tracks: {from: truth, covariance: steady_state, state: draw}
metrics:
  gospa: {c: 10, p: 2}
