"""Runs AB3DMOT's own main.py on the training half of KITTI tracking (no part of the project).

Started by run_ab3dmot.py with the benchmark environment's Python (3.6, AB3DMOT's pinned
packages), in a temporary copy of AB3DMOT laid out as it expects; keep this file to Python 3.6.

    python ab3dmot_driver.py SEQS TIMING_JSON        (SEQS: 0000,0002,...)

AB3DMOT's main.py knows the KITTI splits "val" and "test" only (its get_subfolder_seq stops on
any other), and its initialize() always loads the ego poses (oxts), which this data does not
have. Two substitutions, nothing else, make it run here: the split "train" is "val"'s layout
(data/KITTI/tracking/training) with the training sequences, and the ego poses are None (the
tracker then skips ego-motion compensation; the configuration says ego_com: false as well).
main() then runs as `python3 main.py --dataset KITTI --split train --det_name pointrcnn`
would. Written to TIMING_JSON: the wall and CPU (process) time of main(), and the CPU time
inside AB3DMOT's track() calls (the part its own timing measures in wall time, which is in its
log, results/KITTI/log/); CPU time is what another load on the machine changes least.
"""

import argparse
import json
import os
import sys
import time


def main():
    seqs = sys.argv[1].split(",")
    timing_json = sys.argv[2]
    sys.path.insert(0, os.getcwd())

    import AB3DMOT_libs.utils as utils
    import main as ab3dmot
    import scripts.post_processing.combine_trk_cat as combine

    kitti_layout = utils.get_subfolder_seq

    def with_train_split(dataset, split):
        if dataset == "KITTI" and split == "train":
            subfolder, det_id2str, hw, _, root = kitti_layout(dataset, "val")
            return subfolder, det_id2str, hw, list(seqs), root
        return kitti_layout(dataset, split)

    ab3dmot.get_subfolder_seq = with_train_split
    combine.get_subfolder_seq = with_train_split
    utils.load_oxts = lambda path: None

    import AB3DMOT_libs.model as model

    track = model.AB3DMOT.track
    track_cpu = [0.0]

    def timed_track(self, *args, **kwargs):
        start = time.process_time()
        result = track(self, *args, **kwargs)
        track_cpu[0] += time.process_time() - start
        return result

    model.AB3DMOT.track = timed_track

    args = argparse.Namespace(dataset="KITTI", split="train", det_name="pointrcnn")
    start, start_cpu = time.perf_counter(), time.process_time()
    ab3dmot.main(args)
    wall, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    timing = {"wall_seconds_main": wall, "cpu_seconds_main": cpu, "cpu_seconds_track": track_cpu[0]}
    with open(timing_json, "w") as f:
        json.dump(timing, f)


if __name__ == "__main__":
    main()
