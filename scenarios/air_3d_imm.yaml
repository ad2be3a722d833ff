# The air picture of air_3d.yaml (eight aircraft at 3-10 km altitude and 150-250 m/s, some
# turning at 1.5-3 g and climbing or descending, one 3-D radar with a 4 s revisit and clutter)
# tracked by IMM tracks: constant velocity in 3-D and a coordinated turn in the x-y plane with
# a vertical constant velocity, in the common state [x, y, z, vx, vy, vz, omega].
name: air_3d_imm
description: air_3d.yaml's aircraft under IMM tracks (3-D constant velocity + coordinated turn).
seed: 3
timing: {frames: 90, dt: 4.0}
region: {x: [-80000, 80000], y: [-80000, 80000], z: [0, 15000]}
targets:
  - state: [42990, 13298, 3000, -150.0, 0.0, 0]
    motion:
      segments:
        - {straight: 60}
        - {turn: {g: 2}, duration: 40, direction: left}
        - {straight: 80}
  - state: [20995, 39802, 4000, -14.0, -163.7, 0]
    motion:
      segments:
        - {straight: 40}
        - {climb: {rate: 15}, duration: 80}
  - state: [-13298, 42990, 5000, 0.0, -178.6, 0]
    motion:
      segments:
        - {straight: 100}
        - {turn: {g: 3}, duration: 20, direction: right}
        - {descend: {rate: 10}, duration: 60}
  - state: [-39802, 20995, 6000, 192.2, -16.4, 0]
  - state: [-42990, -13298, 7000, 207.1, 0.0, 0]
    motion:
      segments:
        - {straight: 80}
        - {turn: {g: 1.5}, duration: 60, direction: left, climb: {rate: 8}}
  - state: [-20995, -39802, 8000, 18.9, 220.6, 0]
    motion:
      segments:
        - {straight: 120}
        - {turn: {g: 2.5}, duration: 30, direction: right}
        - {descend: {rate: 20}, duration: 40}
  - state: [13298, -42990, 9000, 0.0, 235.7, 0]
  - state: [39802, -20995, 10000, -249.0, 21.3, 0]
    motion:
      segments:
        - {straight: 50}
        - {turn: {g: 3}, duration: 15, direction: left}
        - {straight: 60}
        - {turn: {g: 3}, duration: 15, direction: right}
sensors:
  - name: radar
    model: {range_azimuth_elevation: {position: [0, 0, 0]}}
    p_d: 0.9
    fov: {max_range: 100000, elevation_deg: [0, 60]}
    clutter: {rate: 10}
    noise: {R: [2500, 2.7e-5, 2.7e-5]}       # 50 m in range, 0.3 deg in azimuth and elevation
tracker:
  strategy: gnn-assoll
  gate: 0.999
  motion:
    imm:
      models:
        - {model: cv, q: 1}
        - {model: ct, q: 1, q_omega: 0.001, q_z: 1}
      sojourn: [120, 40]
      initial: [0.8, 0.2]
      fill: {omega: [0, 0.0025]}   # a straight leg's turn rate: mean 0, std 0.05 rad/s
  motions:
    cv: {model: cv, q: 5}
    ct: {model: ct, q: 5, q_omega: 0.001, q_z: 1}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 1000, velocity_std: 300, turn_rate_std: 0.05}
metrics: {gospa: {c: 1000, p: 2}}
