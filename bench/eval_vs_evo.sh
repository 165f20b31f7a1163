#!/usr/bin/env bash
# Benchmark of docs/design.md §9 "Evaluation": slamcorr eval vs evo_rpe + evo_ape on KITTI 00 (ORB-SLAM2).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked --bin slamcorr
[ -x bench/.venv/bin/evo_rpe ] || bash bench/setup_venv.sh
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); load: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 bench/eval_vs_evo.py
