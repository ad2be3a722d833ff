# The targets of maneuvering.yaml (eight targets converging on the centre, alternating straight
# legs with 3-5 g coordinated turns, one position sensor with clutter) tracked by interacting
# multiple model (IMM) tracks: constant velocity and a coordinated turn with the rate in the
# state, switching as a Markov chain of mean sojourn times 20 s (straight) and 6 s (turning).
# tracker.motions names the single models for a comparison over motion models
# (--strategies gnn-assoll:motion=cv, ...; docs/scenarios.md, "IMM motion").
name: maneuvering_imm
description: maneuvering.yaml's targets under IMM tracks (constant velocity + coordinated turn).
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
  strategy: gnn-assoll
  gate: 0.999
  motion:
    imm:
      models:
        - {model: cv, q: 1}
        - {model: ct, q: 1, q_omega: 0.01}
      sojourn: [20, 6]
      initial: [0.8, 0.2]
      fill: {omega: [0, 0.04]}   # a straight leg's turn rate: mean 0, std 0.2 rad/s
  motions:
    imm:
      imm:
        models: [{model: cv, q: 1}, {model: ct, q: 1, q_omega: 0.01}]
        sojourn: [20, 6]
        initial: [0.8, 0.2]
        fill: {omega: [0, 0.04]}
    cv: {model: cv, q: 5}
    ct: {model: ct, q: 5, q_omega: 0.01}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 100, velocity_std: 150, turn_rate_std: 0.1}
metrics: {gospa: {c: 100, p: 2}}
