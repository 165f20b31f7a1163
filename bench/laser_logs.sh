#!/usr/bin/env bash
# Streaming read of the Freiburg logs by `slamcorr info`: wall time (median of N runs),
# throughput over the file size, and peak resident memory (`/usr/bin/time -v`).
# Usage: bench/laser_logs.sh [N [LOG...]]   (after `cargo build --release -p slamcorr-cli`)
# LOG: files or rosbag2 directories (their files' total size); default: the Freiburg logs.
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-7}
BIN=${BIN:-target/release/slamcorr}
DATA=../shared/data/freiburg
echo "nproc $(nproc); $(grep -m1 'model name' /proc/cpuinfo); $(uptime)"
echo "| log | MB | median s | MB/s | max RSS MB | scans |"
echo "|---|---:|---:|---:|---:|---:|"
logs=("$DATA"/bags/{intel,aces,fr079,mit-csail}.orig.bag "$DATA"/carmen/mit-csail.clf "$DATA"/carmen/freiburg-079-corrected.log.gz)
(( $# > 1 )) && logs=("${@:2}")
for f in "${logs[@]}"; do
  bytes=$(find "$f" -type f -printf '%s\n' | awk '{s += $1} END {print s}')
  times=(); rss=0
  for _ in $(seq "$N"); do
    out=$( { /usr/bin/time -v "$BIN" info "$f" --json /dev/null >/dev/null; } 2>&1 )
    t=$(grep 'Elapsed (wall clock)' <<<"$out" | awk '{print $NF}' | awk -F: '{ if (NF==3) print $1*3600+$2*60+$3; else print $1*60+$2 }')
    r=$(grep 'Maximum resident set size' <<<"$out" | awk '{print $NF}')
    times+=("$t"); (( r > rss )) && rss=$r
  done
  med=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}')
  scans=$("$BIN" info "$f" --json - | grep '"scans"' | tr -dc 0-9)
  awk -v n="$(basename "$f")" -v b="$bytes" -v m="$med" -v r="$rss" -v s="$scans" \
    'BEGIN{printf "| %s | %.2f | %.3f | %.1f | %.1f | %s |\n", n, b/1e6, m, (m>0? b/1e6/m : 0), r/1024, s}'
done
