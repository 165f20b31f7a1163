#!/usr/bin/env python3
"""Times `slamcorr eval` against `evo_rpe` + `evo_ape` on the same 2D TUM files (KITTI 00, ORB-SLAM2
estimate from evo's own test data), and checks that the RPE numbers agree.

Usage: bench/eval_vs_evo.sh (builds slamcorr in release, sets up bench/.venv with evo, runs this).
Prints medians over repeated runs; the numbers go into BENCHMARKS.md.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "..", "shared", "data", "kitti", "evo")
SLAMCORR = os.path.join(ROOT, "target", "release", "slamcorr")
VENV_BIN = os.path.join(ROOT, "bench", ".venv", "bin")


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def median_time(cmds, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for cmd in cmds:
            run(cmd)
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def main():
    tmp = tempfile.mkdtemp(prefix="slamcorr-bench-")
    gt, est = os.path.join(tmp, "gt.tum"), os.path.join(tmp, "orb.tum")
    times = os.path.join(DATA, "KITTI_00_gt_times.txt")
    for src, dst in [("KITTI_00_gt.txt", gt), ("KITTI_00_ORB.txt", est)]:
        run([SLAMCORR, "convert", "--in", os.path.join(DATA, src), "--in-format", "kitti",
             "--times", times, "--out", dst, "--out-format", "tum"])

    out_json = os.path.join(tmp, "eval.json")
    ours = [[SLAMCORR, "eval", "--format", "tum", "--gt", gt, "--est", est, "--json", out_json]]
    evo = [[os.path.join(VENV_BIN, "evo_rpe"), "tum", gt, est, "--delta", "1", "--delta_unit", "f",
            "--save_results", os.path.join(tmp, "rpe.zip"), "--no_warnings"],
           [os.path.join(VENV_BIN, "evo_ape"), "tum", gt, est,
            "--save_results", os.path.join(tmp, "ape.zip"), "--no_warnings"]]
    t_ours, all_ours = median_time(ours, 21)

    def evo_once():
        for name in ("rpe.zip", "ape.zip"):
            path = os.path.join(tmp, name)
            if os.path.exists(path):
                os.remove(path)
        start = time.perf_counter()
        for cmd in evo:
            run(cmd)
        return time.perf_counter() - start

    all_evo = [evo_once() for _ in range(5)]
    t_evo = statistics.median(all_evo)

    ours_rpe = json.load(open(out_json))["rpe"]["trans_m"]["rmse"]
    import zipfile
    with zipfile.ZipFile(os.path.join(tmp, "rpe.zip")) as z:
        evo_rpe = json.loads(z.read("stats.json"))["rmse"]
    result = {
        "frames": 4541,
        "slamcorr_eval_median_s": t_ours,
        "evo_rpe_plus_ape_median_s": t_evo,
        "speedup": t_evo / t_ours,
        "rpe_trans_rmse_slamcorr_m": ours_rpe,
        "rpe_trans_rmse_evo_m": evo_rpe,
        "runs": {"slamcorr": len(all_ours), "evo": len(all_evo)},
    }
    print(json.dumps(result, indent=2))
    if abs(ours_rpe - evo_rpe) > 1e-9 * abs(evo_rpe):
        print("RPE disagrees with evo", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
