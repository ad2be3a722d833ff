# heavy_clutter.yaml with detection scores: each detection carries a confidence, N(6, 1.5^2) for
# a target's, N(2, 1.5^2) for clutter (the same truth and detections as heavy_clutter: the
# scores come from a random stream of their own). The tracker reads them through the exact log
# ratio of the two normals, l(s) = (6 - 2) s / 1.5^2 + (2^2 - 6^2) / (2 * 1.5^2)
# = 1.7778 s - 7.1111, in gnn-assoll's false-detection densities and in the score logic, whose
# class test (confirm_evidence, docs/lifecycle.md) also asks the summed l of a track's
# detections to be positive.
name: scored_clutter
description: heavy_clutter with detection confidences in the likelihood and the class test.
seed: 3
timing: {frames: 40, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - {state: [-600, -600, 12, 8], motion: {q: 0.01}}
  - {state: [600, -500, -10, 9], motion: {q: 0.01}}
  - {state: [-500, 500, 9, -11], motion: {q: 0.01}}
  - {state: [500, 600, -12, -10], motion: {q: 0.01}}
  - {state: [0, -800, 1, 14], motion: {q: 0.01}}
  - {state: [-800, 0, 14, -1], motion: {q: 0.01}}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 100}
    noise: {R: [[25, 0], [0, 25]]}
    scores: {target: [6.0, 1.5], clutter: [2.0, 1.5]}
tracker:
  strategy: gnn-assoll
  gate: 0.99
  motion: {q: 0.05}
  score_model: {logistic: {slope: 1.7778, intercept: -7.1111}}
  lifecycle: {logic: score, confirm_threshold: 8.0, delete_drop: 7.0, confirm_evidence: 0.0}
  initiation: {position_std: 1000, velocity_std: 15}
metrics:
  gospa: {c: 20, p: 2}
