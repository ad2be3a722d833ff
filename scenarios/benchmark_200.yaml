# The benchmark load of benchmarks/bench_quality.py and benchmarks/vs_stonesoup.py with 200 targets
# (clutter variant): targets uniform in [-1000, 1000]^2 m, speeds U(-10, 10) m/s per axis,
# q = 0.05 m^2/s^3, R = diag(25, 25) m^2, P_D 0.9, Poisson clutter 20 per frame, 100 frames of
# 1 s. The tracker has the benchmarks' settings: gate chi2.cdf(9, 2) (Mahalanobis distance 3),
# confirm 3 of 4, delete after 5 misses, one-point initiation with velocity std 10 / sqrt(3),
# beta_FD = 20 / 4e6, beta_NT = 1e-8. Same distribution as benchmarks/common.py standard_load,
# not the same draws (the scenario simulator has its own random streams).
# benchmark_10.yaml, benchmark_50.yaml and benchmark_200.yaml differ only in the count.
name: benchmark_200
description: Benchmark load, 200 targets uniform over 2 km x 2 km, P_D 0.9, 20 clutter per scan.
seed: 0
timing: {frames: 100, dt: 1.0}
region: {x: [-1000, 1000], y: [-1000, 1000]}
targets:
  - group:
      count: 200
      birth_frame: 0
      box: {x: [-1000, 1000], y: [-1000, 1000], vx: [-10, 10], vy: [-10, 10]}
      motion: {q: 0.05}
sensors:
  - name: radar
    model: H1
    p_d: 0.9
    clutter: {rate: 20}
    noise: {R: [[25, 0], [0, 25]]}
tracker:
  strategy: gnn-maha
  gate: 0.9888910034617577
  p_d: 0.9
  beta_fd: 5.0e-6
  beta_nt: 1.0e-8
  motion: {q: 0.05}
  lifecycle: {confirm: [3, 4], delete_misses: 5}
  initiation: {method: one-point, position_std: 1000, velocity_std: 5.773502691896258}
metrics:
  gospa: {c: 50, p: 2}
