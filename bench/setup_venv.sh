#!/usr/bin/env bash
# Creates bench/.venv (git-ignored) with the Python peers used by the benchmarks and golden data:
# evo (MichaelGrupp/evo, the reference for RPE / APE / association). Idempotent: re-running keeps
# an existing venv whose evo matches EVO_VERSION.
#
#   bash bench/setup_venv.sh          # then: bench/.venv/bin/evo_rpe --help
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
EVO_VERSION="${EVO_VERSION:-1.38.1}"

if [[ -x "$venv/bin/python" ]] && "$venv/bin/python" -c "import importlib.metadata as m, sys; sys.exit(m.version('evo') != '$EVO_VERSION')" 2>/dev/null; then
    echo "bench/.venv already has evo $EVO_VERSION"
    exit 0
fi
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "evo==$EVO_VERSION"
"$venv/bin/python" -c "import importlib.metadata as m; print('bench/.venv: evo', m.version('evo'))"
