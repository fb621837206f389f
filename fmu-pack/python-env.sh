# Sourced by the README's commands: makes .venv (Python 3 with fmpy and the test tools) if it
# is missing or incomplete, and sets PY to its interpreter.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY="$VENV/bin/python"
if ! "$PY" -c "import fmpy, numpy, matplotlib, pytest, lxml, xdist, pandas, pyarrow, tqdm, distributed, libcosimpy" 2>/dev/null; then
    echo "setting up the Python environment in $VENV"
    python3 -m venv "$VENV"
    "$PY" -m pip install --quiet --upgrade pip
    "$PY" -m pip install --quiet -r "$ROOT/tests/requirements.txt"
fi
