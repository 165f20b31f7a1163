#!/usr/bin/env bash
# Regenerates the evo golden data of the metrics tests (crates/metrics/tests/golden/evo_kitti00_orb/):
# KITTI 00 ground truth and ORB-SLAM2 estimate (evo's own test data, ../shared/data/kitti/evo),
# projected to 2D TUM files by slamcorr's own KITTI reader and TUM writer, then scored by
# evo_rpe / evo_ape (bench/.venv, made by bench/setup_venv.sh). Every JSON file keeps the exact
# command, the evo version, evo's statistics and its full error array (repr floats: exact).
#
#   bash bench/evo_golden.sh
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="$repo/../shared/data/kitti/evo"
out="$repo/crates/metrics/tests/golden/evo_kitti00_orb"
work="$(mktemp -d /tmp/slamcorr-evo-golden.XXXXXX)"
trap 'rm -rf "$work"' EXIT

bash "$repo/bench/setup_venv.sh"
venv="$repo/bench/.venv"
mkdir -p "$out"

# 1. 2D TUM files with `slamcorr convert` (KITTI reader with the times file, TUM writer).
cargo build --quiet --release --locked --bin slamcorr --manifest-path "$repo/Cargo.toml"
for name in KITTI_00_gt KITTI_00_ORB; do
  "$repo/target/release/slamcorr" convert --in "$data/$name.txt" --in-format kitti \
    --times "$data/KITTI_00_gt_times.txt" --out "$work/$name.tum" --out-format tum
done
# evo writes its settings under $HOME/.evo: keep that out of the real home (after cargo, which
# needs the real HOME to find its toolchain).
export MPLBACKEND=Agg HOME="$work/home"
mkdir -p "$HOME"

# 2. evo runs: name, then the arguments after `evo_rpe tum REF EST` / `evo_ape tum REF EST`.
runs=(
  "rpe_f1_trans|rpe|--delta 1 --delta_unit f -r trans_part"
  "rpe_f1_rot|rpe|--delta 1 --delta_unit f -r angle_rad"
  "rpe_m10_trans|rpe|--delta 10 --delta_unit m -r trans_part"
  "rpe_m10_rot|rpe|--delta 10 --delta_unit m -r angle_rad"
  "rpe_f10_all_trans|rpe|--delta 10 --delta_unit f --all_pairs -r trans_part"
  "rpe_f10_all_rot|rpe|--delta 10 --delta_unit f --all_pairs -r angle_rad"
  "rpe_m10_all_trans|rpe|--delta 10 --delta_unit m --all_pairs -r trans_part"
  "rpe_m10_all_rot|rpe|--delta 10 --delta_unit m --all_pairs -r angle_rad"
  "ape_trans|ape|-r trans_part"
  "ape_rot|ape|-r angle_rad"
  "ape_align_trans|ape|--align -r trans_part"
  "ape_align_rot|ape|--align -r angle_rad"
)
cd "$work"
for run in "${runs[@]}"; do
  IFS='|' read -r name tool args <<<"$run"
  # shellcheck disable=SC2086
  "$venv/bin/evo_$tool" tum KITTI_00_gt.tum KITTI_00_ORB.tum $args --no_warnings --save_results "$name.zip" > "$name.log"
  "$venv/bin/python" - "$name" "$tool" "evo_$tool tum KITTI_00_gt.tum KITTI_00_ORB.tum $args" "$out/$name.json" <<'PY'
import importlib.metadata, json, sys
import numpy as np
from evo.tools import file_interface
name, tool, command, path = sys.argv[1:]
res = file_interface.load_res_file(f"{name}.zip")
ref = file_interface.read_tum_trajectory_file("KITTI_00_gt.tum")
doc = {
    "evo_version": importlib.metadata.version("evo"),
    "command": command,
    "inputs": "KITTI_00_gt.txt / KITTI_00_ORB.txt with KITTI_00_gt_times.txt (../shared/data/kitti/evo), "
              "converted to 2D TUM by slamcorr convert --in-format kitti --times KITTI_00_gt_times.txt --out-format tum",
    "title": res.info["title"],
    "stats": {k: float(v) for k, v in sorted(res.stats.items())},
    "error_array": [float(v) for v in res.np_arrays["error_array"]],
}
if tool == "rpe":
    # evo stores the timestamps of the estimate at its delta_ids (the end index j of every pair).
    stamps = res.np_arrays["timestamps"]
    ids = np.searchsorted(ref.timestamps, stamps)
    assert np.all(ref.timestamps[ids] == stamps)
    doc["delta_ids"] = [int(i) for i in ids]
if "alignment_transformation_sim3" in res.np_arrays:
    doc["alignment_transformation_sim3"] = res.np_arrays["alignment_transformation_sim3"].tolist()
with open(path, "w") as f:
    json.dump(doc, f, indent=0)
    f.write("\n")
print(f"{name}: n={len(doc['error_array'])} rmse={doc['stats']['rmse']!r}")
PY
done
