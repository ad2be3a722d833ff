# Maneuvering targets that cross: four targets at 100 m/s meet near the origin, two of them
# turning (3-5 g) just as their paths cross, seen by one position sensor (10 m noise) with
# clutter. A constant-velocity track lags through the turn beside another target's detections,
# where it can lose its target and a new track is born; IMM tracks (constant velocity +
# coordinated turn) follow the turn. tracker.motions names the single models for a comparison
# (--strategies mht:motion=cv, ...; docs/scenarios.md, "IMM motion").
name: maneuvering_crossing_imm
description: Four targets crossing near the origin, two turning at the crossing; IMM tracks.
seed: 5
timing: {frames: 50, dt: 1.0}
region: {x: [-3000, 3000], y: [-3000, 3000]}
targets:
  - state: [-2000, 0, 100, 0]
    motion:
      segments:
        - {straight: 19}
        - {turn: {g: 4}, duration: 8, direction: left}
  - state: [0, -2000, 0, 100]
    motion:
      segments:
        - {straight: 50}
  - state: [2000, 60, -100, 0]
    motion:
      segments:
        - {straight: 19}
        - {turn: {g: 3}, duration: 10, direction: right}
  - state: [-1400, -1420, 70.7, 70.7]
    motion:
      segments:
        - {straight: 22}
        - {turn: {g: 5}, duration: 4, direction: right}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 10}
    noise: {R: [100, 100]}
tracker:
  strategy: mht
  options: {max_hypotheses: 10, n_scan: 3}
  gate: 0.999
  motion:
    imm:
      models:
        - {model: cv, q: 1}
        - {model: ct, q: 1, q_omega: 0.01}
      sojourn: [20, 6]
      initial: [0.8, 0.2]
      fill: {omega: [0, 0.04]}
  motions:
    cv: {model: cv, q: 5}
    ct: {model: ct, q: 5, q_omega: 0.01}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 50, velocity_std: 150, turn_rate_std: 0.1}
metrics: {gospa: {c: 100, p: 2}}
