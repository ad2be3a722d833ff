# `tracker track` configuration for KITTI tracking's PointRCNN Car detections (AB3DMOT's
# detection files), docs/realdata.md:
#   tracker track DET_DIR --config scenarios/realdata/kitti_pointrcnn_car.yaml --out OUT
# Every value was chosen on the training half (sequences 0000 0002 0003 0004 0005 0007 0009 0011
# 0017 0020) only; the held-out half was not looked at.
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
tracker:
  strategy: gnn-assoll
  gate: 0.999
  # P_D: the share of truth boxes with a detection within 2 m; beta_FD: the unmatched detections
  # per frame (2.7) over the bird's-eye field of about 80 m x 70 m; beta_NT: new cars per frame
  # over the same field, rounded
  p_d: 0.87
  beta_fd: 5.0e-4
  beta_nt: 1.0e-5
  motion: {q: 4.0}
  # the score logic reads each detection's score through the score model; its thresholds were
  # the better of two tried on the training half (history logic 2/3: bird's-eye MOTA 71.7)
  lifecycle: {logic: score, confirm_threshold: 4.0, delete_drop: 6.0}
  initiation: {position_std: 1.0, velocity_std: 10.0}
