# `tracker track` configuration for KITTI tracking's PointRCNN Car detections (AB3DMOT's
# detection files), docs/realdata.md:
#   tracker track DET_DIR --config scenarios/realdata/kitti_pointrcnn_car.yaml --out OUT
# Every value was chosen on the training half (sequences 0000 0002 0003 0004 0005 0007 0009 0011
# 0017 0020) only; the held-out half was not looked at. The grids are
# benchmarks/realdata/tune.py runs, scored by the bird's-eye evaluation (kitti_eval.py --only bev);
# benchmarks/realdata/README.md has them.
name: kitti_pointrcnn_car
description: PointRCNN Car boxes tracked on the bird's-eye plane (camera x, z), scores in the likelihood.
detections:
  format: ab3dmot
  type: Car
  dt: 0.1
  # the covariance of detection minus truth (bird's-eye centre) over the detections matched to a
  # Car or Van truth box within 2 m: var x 0.0142, var z 0.0405, covariance -0.00
  noise: {R: [[0.015, 0.0], [0.0, 0.04]]}
  # fit_score_model on those matched (16,835) and unmatched (11,187) detections' scores
  score_model: {logistic: {slope: 0.6295, intercept: -2.5092}}
output:
  # delayed decisions (docs/realdata.md): a confirmed track is written from its first detection,
  # and with its predictions in the gaps between its detections; each raised bird's-eye MOTA
  # (82.65 -> 84.06 for fill_gaps, on top of from_birth and confirm_evidence)
  from_birth: true
  fill_gaps: true
tracker:
  strategy: gnn-assoll       # gnn-maha, mht and jpda were within 0.3 MOTA of it (README)
  gate: 0.999
  # re-acquisition (docs/lifecycle.md) off: on the training half it lowered sAMOTA 90.42 -> 88.15,
  # the 3-D MOTA 83.81 -> 83.64 and the bird's-eye MOTA 84.06 -> 83.90 (gnn-assoll)
  reacquire: false
  # P_D: the share of truth boxes with a detection within 2 m; beta_FD: the unmatched detections
  # per frame (2.7) over the bird's-eye field of about 80 m x 70 m; beta_NT: new cars per frame
  # over the same field, rounded. A grid of p_d 0.8 / 0.9 x beta_fd 2.5e-4 / 1e-3 stayed within
  # 0.6 MOTA of these measured values, which were kept
  p_d: 0.87
  beta_fd: 5.0e-4
  beta_nt: 1.0e-5
  # q 4 / 8 / 16 gave the same MOTA within 0.1 on average; 16 was the best with the rest below
  motion: {q: 16.0}
  # score logic with the class test (docs/lifecycle.md): confirm_evidence -2 / 0 / 1 averaged
  # MOTA 82.3 / 81.9 / 81.6 over the grid; confirm_threshold 2 / 4 / 6 made no difference once
  # the evidence decides; delete_drop 12 / 16 / 24: 82.2 / 82.0 / 81.6
  lifecycle: {logic: score, confirm_threshold: 4.0, delete_drop: 12.0, confirm_evidence: -2.0}
  initiation: {position_std: 1.0, velocity_std: 10.0}
