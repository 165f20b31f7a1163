#!/usr/bin/env python3
"""The online Corrector called from Python: µs per frame, the call overhead included.

    slamcorr train --features ds --format kitti --gt poses/00.txt --est simple_online/00.txt ... \
        --gt poses/07.txt --est simple_online/07.txt --out ds.model
    bench/python_corrector.py ds.model [--est ../shared/data/kitti/simple_online/08.txt] [--runs 9]

Each run makes a fresh Corrector and pushes every pose of the estimate (a tuple, as a SLAM loop
would) with `time.perf_counter_ns` around the whole loop; prints the median over runs (and the
range), with the CPU, the kernels, the date and the commit.
"""

import argparse
import datetime
import statistics
import subprocess
import time
from pathlib import Path

import slamcorr

REPO = Path(__file__).resolve().parents[1]


def cpu() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "?"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model")
    p.add_argument("--est", default=str(REPO.parent / "shared/data/kitti/simple_online/08.txt"))
    p.add_argument("--runs", type=int, default=9)
    args = p.parse_args()
    model = slamcorr.Model.load(args.model)
    poses = [tuple(row) for row in slamcorr.Trajectory.read(args.est).poses.tolist()]
    per_frame_us = []
    for _ in range(args.runs):
        corrector = slamcorr.Corrector(model)
        push = corrector.push
        t0 = time.perf_counter_ns()
        for pose in poses:
            push(pose)
        per_frame_us.append((time.perf_counter_ns() - t0) / 1e3 / len(poses))
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    print(f"cpu: {cpu()}; kernels: {slamcorr.simd_level()}; {datetime.date.today()}; commit {commit.stdout.strip()}")
    print(f"model {args.model} ({model.features}), {len(poses)} frames of {args.est}, {args.runs} runs")
    print(
        f"python_corrector_us_per_frame: {statistics.median(per_frame_us):.3f} "
        f"(range {min(per_frame_us):.3f}-{max(per_frame_us):.3f})"
    )


if __name__ == "__main__":
    main()
