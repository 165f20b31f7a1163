#!/usr/bin/env bash
# Installs scikit-learn and numpy into a virtual environment for bench/sklearn_mlp.py.
# Usage: bench/sklearn_setup.sh [VENV_DIR]   (default bench/.venv, git-ignored)
set -euo pipefail
venv="${1:-$(dirname "$0")/.venv}"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet "scikit-learn>=1.3" "numpy>=1.24"
"$venv/bin/python" -c "import sklearn, numpy; print('scikit-learn', sklearn.__version__, 'numpy', numpy.__version__)"
