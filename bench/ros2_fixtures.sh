#!/usr/bin/env bash
# Converts ROS 1 bags to ROS 2 bags (rosbag2 directories: metadata.yaml + one storage file) with
# the independent `rosbags` library (bench/ros2_fixtures.py: its converter, in the bags' file
# order), so the ROS 2 readers are checked against bags they did not write. Makes its own venv
# (bench/.venv-ros2, git-ignored; ROS2_VENV overrides) with rosbags.
#
#   bash bench/ros2_fixtures.sh OUT_DIR STYLE BAG...
#
# STYLE: mcap (uncompressed chunks, rosbags' default), mcap-zstd (zstd-compressed chunks,
# rosbags' "storage" compression) or sqlite3; or kitti-mcap / kitti-sqlite3, where each BAG is a
# KITTI raw drive directory whose Velodyne sweeps become PointCloud2 messages
# (bench/ros2_kitti.py). Each BAG (NAME.orig.bag, NAME.bag or a drive NAME/)
# becomes OUT_DIR/NAME-STYLE/; an existing one is kept (a cache: conversions are written to a
# temporary directory and renamed, so a present directory is complete).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${ROS2_VENV:-$here/.venv-ros2}"
ROSBAGS_VERSION="0.11.9"
if [[ $# -lt 3 ]]; then
    echo "usage: $0 OUT_DIR mcap|mcap-zstd|sqlite3|kitti-mcap|kitti-sqlite3 BAG..." >&2
    exit 2
fi
out="$1"; style="$2"; shift 2
case "$style" in
    mcap|mcap-zstd|sqlite3) script=ros2_fixtures.py; kind=f ;;
    kitti-mcap|kitti-sqlite3) script=ros2_kitti.py; kind=d ;;
    *) echo "error: unknown style '$style' (mcap, mcap-zstd, sqlite3, kitti-mcap or kitti-sqlite3)" >&2; exit 2 ;;
esac
if ! { [[ -x "$venv/bin/rosbags-convert" ]] && "$venv/bin/python" -c "import importlib.metadata as m, sys; sys.exit(m.version('rosbags') != '$ROSBAGS_VERSION')" 2>/dev/null; }; then
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet "rosbags==$ROSBAGS_VERSION"
fi
mkdir -p "$out"
for bag in "$@"; do
    test "-$kind" "$bag" || { echo "error: no such bag or drive: $bag" >&2; exit 2; }
    name="$(basename "$bag")"; name="${name%.bag}"; name="${name%.orig}"
    dst="$out/$name-$style"
    [[ -d "$dst" ]] && continue
    tmp="$out/.$name-$style.tmp.$$"
    rm -rf "$tmp"
    "$venv/bin/python" "$here/$script" "$bag" "$tmp" "$style"
    # rosbags names the storage file after the destination directory: give it the final name.
    for f in "$tmp"/.*.tmp.*; do
        [[ -e "$f" ]] || continue
        ext="${f##*.tmp.$$}"
        mv "$f" "$tmp/$name-$style$ext"
    done
    sed -i "s/\.$name-$style\.tmp\.$$/$name-$style/g" "$tmp/metadata.yaml"
    mv "$tmp" "$dst"
    echo "$dst"
done
