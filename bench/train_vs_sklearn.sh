#!/usr/bin/env bash
# Time to scikit-learn's held-out RMSE (BENCHMARKS.md, "Training 5 x [30 x 25 x 2]"): rounds of
# scikit-learn's L-BFGS at 100/200/400/800 iterations and the slamcorr settings that reach their
# RMSE, one thread each, alternated so that the VM's changing speed hits both alike.
# Usage: bench/train_vs_sklearn.sh [ROUNDS] [VENV] [DUMP]
#   VENV: a venv with scikit-learn (made by bench/sklearn_setup.sh if it has none), default bench/.venv
#   DUMP: the bench's design matrices, written first if missing (slamcorr bench correct --dump)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-3}"
venv="${2:-bench/.venv}"
dump="${3:-target/bench-dump}"
"$venv/bin/python" -c "import sklearn" 2>/dev/null || bash bench/sklearn_setup.sh "$venv"
cargo build --release --locked -p slamcorr-cli
bin=target/release/slamcorr
[ -f "$dump/x_train.npy" ] || "$bin" bench correct --dump "$dump" --train-only --lr 1e-2 --epochs 15 --val 0
grep -m1 'model name' /proc/cpuinfo
slamcorr() { RAYON_NUM_THREADS="$1" "$bin" bench correct --train-only --val 0 "${@:2}" 2>&1 | grep -o "in [0-9.]* s, CPU.*std units)"; }
for _ in $(seq "$rounds"); do
  uptime
  for it in 100 200 400 800; do
    echo -n "scikit-learn lbfgs $it: "
    "$venv/bin/python" bench/sklearn_mlp.py "$dump" lbfgs "$it" --threads 1 --reps 1 2>&1 | tail -1 | sed 's/.*frames: //'
  done
  for e in 20 50 100 120; do echo -n "slamcorr adam cosine 2e-2, $e epochs: "; slamcorr 1 --optimizer adam --lr 2e-2 --schedule cosine --epochs "$e"; done
  echo -n "slamcorr adam-lbfgs 80 + 250 (L-BFGS memory 80): "; slamcorr 1 --optimizer adam-lbfgs --lr 2e-2 --schedule cosine --epochs 80 --polish 250
  echo -n "slamcorr adam-lbfgs 80 + 250, two threads: "; slamcorr 2 --optimizer adam-lbfgs --lr 2e-2 --schedule cosine --epochs 80 --polish 250
  echo -n "slamcorr lbfgs 800 (memory 80): "; slamcorr 1 --optimizer lbfgs --epochs 800
done
uptime
