#!/usr/bin/env python3
"""Resident memory along a `slamcorr slam` run: reads OUT/memory.csv (frame, rss_kb, map_bytes,
one row every 100 frames) and prints the mean RSS of the first and the last fifth of the run and
their ratio (the flatness figure of BENCHMARKS.md). Usage: bench/slam_memory.py OUT/memory.csv"""
import csv, sys

rows = [(int(r["frame"]), int(r["rss_kb"]), int(r["map_bytes"])) for r in csv.DictReader(open(sys.argv[1]))]
n = rows[-1][0] + 1
first = [r for r in rows if r[0] < n / 5]
last = [r for r in rows if r[0] >= n * 4 / 5]
mean = lambda v: sum(v) / len(v)
f_rss, l_rss = mean([r[1] for r in first]), mean([r[1] for r in last])
f_map, l_map = mean([r[2] for r in first]), mean([r[2] for r in last])
print(f"frames {n}: RSS first fifth {f_rss / 1024:.1f} MiB, last fifth {l_rss / 1024:.1f} MiB, ratio {l_rss / f_rss:.3f}; "
      f"map first {f_map / 2**20:.1f} MiB, last {l_map / 2**20:.1f} MiB, peak RSS {max(r[1] for r in rows) / 1024:.1f} MiB")
