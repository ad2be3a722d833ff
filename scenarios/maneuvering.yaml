# Maneuvering targets in 2-D: eight targets converge on the centre, alternating straight legs
# with 3-5 g coordinated turns (left and right) while their paths cross; one position sensor
# with clutter. The tracker's motion model is constant velocity by default: the scenario for
# comparing motion models (tracker.motions names the alternatives; benchmarks/bench_motion.py).
name: maneuvering
description: Eight targets alternating straight legs and 3-5 g turns, crossing near the centre.
seed: 11
timing: {frames: 100, dt: 1.0}
region: {x: [-6000, 6000], y: [-6000, 6000]}
targets:
  - state: [3980, 399, -99.9, 5.0]
    motion:
      segments:
        - {straight: 20}
        - {turn: {g: 3}, duration: 8, direction: left}
        - {straight: 15}
        - {turn: {g: 4}, duration: 6, direction: right}
  - state: [2532, 3097, -56.1, -94.6]
    motion:
      segments:
        - {straight: 25}
        - {turn: {g: 4}, duration: 5, direction: right}
        - {straight: 20}
        - {turn: {g: 3}, duration: 10, direction: left}
  - state: [-399, 3980, -6.0, -119.9]
    motion:
      segments:
        - {straight: 30}
        - {turn: {g: 5}, duration: 4, direction: left}
        - {straight: 20}
        - {turn: {g: 5}, duration: 4, direction: right}
  - state: [-3097, 2532, 111.8, -66.3]
    motion:
      segments:
        - {straight: 15}
        - {turn: {g: 3}, duration: 10, direction: right}
        - {straight: 25}
        - {turn: {g: 4}, duration: 8, direction: right}
  - state: [-3980, -399, 99.9, -5.0]
    motion:
      segments:
        - {straight: 22}
        - {turn: {g: 4}, duration: 6, direction: left}
        - {straight: 18}
        - {turn: {g: 3}, duration: 8, direction: right}
  - state: [-2532, -3097, 56.1, 94.6]
    motion:
      segments:
        - {straight: 28}
        - {turn: {g: 3}, duration: 9, direction: left}
        - {straight: 12}
        - {turn: {g: 5}, duration: 5, direction: left}
  - state: [399, -3980, 6.0, 119.9]
    motion:
      segments:
        - {straight: 18}
        - {turn: {g: 5}, duration: 4, direction: right}
        - {straight: 24}
        - {turn: {g: 4}, duration: 6, direction: left}
  - state: [3097, -2532, -111.8, 66.3]
    motion:
      segments:
        - {straight: 26}
        - {turn: {g: 4}, duration: 7, direction: left}
        - {straight: 16}
        - {turn: {g: 3}, duration: 10, direction: right}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 20}
    noise: {R: [400, 400]}
tracker:
  strategy: gnn-maha
  gate: 0.999
  motion: {model: cv, q: 5}
  # for a comparison over motion models: --strategies gnn-assoll:motion=ct,filter=ukf; ct's
  # q_omega chosen from {0.003, 0.01, 0.03} (and q from {0.5, 2, 5}, which changes little) on
  # seeds 100-103, apart from the seeds a study reports
  motions:
    cv: {model: cv, q: 5}
    ct: {model: ct, q: 5, q_omega: 0.01}
    ca: {model: ca, q: 2}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 100, velocity_std: 150}
metrics: {gospa: {c: 100, p: 2}}
