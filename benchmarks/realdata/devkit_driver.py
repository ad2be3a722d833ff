"""KITTI's CLEAR MOT for Car with every result box (no confidence threshold), by AB3DMOT's own
scripts/KITTI/evaluate.py (no part of the project).

Started by kitti_eval.py with the benchmark environment's Python (3.6), in the temporary layout
evaluate.py expects (scripts/KITTI/evaluate_tracking.seqmap.val, scripts/KITTI/label/,
results/KITTI/SHA/data_0/); keep this file to Python 3.6.

    python devkit_driver.py AB3DMOT_SRC SHA IOU OUT_JSON

evaluate.py's own run (its __main__) reports CLEAR MOT at the one confidence threshold of
highest MOTA among the thresholds of its recall sweep, chosen on the ground truth it scores.
This driver loads the same data through the same class (trackingEvaluation) and calls its
compute3rdPartyMetrics() once with its default threshold (-10000: every box), which is the
first thing evaluate() does too, and writes the figures as JSON.
"""

import json
import os
import sys


def main():
    src, sha, iou, out_json = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
    sys.path.insert(0, os.path.join(src, "scripts", "KITTI"))
    sys.path.insert(0, src)
    import evaluate as ev

    mail = ev.mailpy.Mail("")
    e = ev.trackingEvaluation(
        t_sha=sha, mail=mail, cls="car", eval_3diou=True, eval_2diou=False, num_hypo=1, thres=iou
    )
    if not e.loadTracker():
        raise SystemExit("evaluate.py could not load the results")
    if not e.loadGroundtruth():
        raise SystemExit("evaluate.py could not load the ground truth")
    e.compute3rdPartyMetrics()
    names = (
        "MOTA MOTP MODA MOTAL sMOTA recall precision F1 MT PT ML tp fp fn itp ifn "
        "id_switches fragments n_gt n_igt n_tr n_itr n_gt_trajectories n_tr_trajectories"
    ).split()
    with open(out_json, "w") as f:
        json.dump({n: float(getattr(e, n)) for n in names}, f, indent=2)


if __name__ == "__main__":
    main()
