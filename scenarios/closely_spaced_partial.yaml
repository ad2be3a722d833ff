# Exercises 1-D and 2-D detections competing in one assignment (the paper's mixed tables, over
# time): six targets moving in parallel on a diagonal, 10 m apart in x and in y (2.5 sigmas with
# R = 16 I), one position sensor whose every detection (target or clutter) reports only x
# (H11, the first row of H1, with R[0, 0]) with probability 0.5 and x and y (H1) otherwise,
# P_D 0.9 and light clutter. An x-only detection is 10 m from its neighbours' tracks in x alone:
# the n ln 2pi term of d2_AssoLL decides how it competes with the 2-D detections.
name: closely_spaced_partial
description: Six parallel targets 10 m apart in x and y; half of the detections x-only (H11), R = 16 I, P_D 0.9.
seed: 17
timing: {frames: 50, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - {state: [-275, -25, 10, 0], motion: {q: 0.01}}
  - {state: [-265, -15, 10, 0], motion: {q: 0.01}}
  - {state: [-255, -5, 10, 0], motion: {q: 0.01}}
  - {state: [-245, 5, 10, 0], motion: {q: 0.01}}
  - {state: [-235, 15, 10, 0], motion: {q: 0.01}}
  - {state: [-225, 25, 10, 0], motion: {q: 0.01}}
sensors:
  - name: radar
    model: H1
    partial: {rows: [0], probability: 0.5}
    p_d: 0.9
    clutter: {rate: 5}
    noise: {R: [[16, 0], [0, 16]]}
tracker:
  strategy: gnn-assoll
  gate: 0.99
  motion: {q: 0.05}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 1000, velocity_std: 15}
metrics:
  gospa: {c: 20, p: 2}
