# Sourced by the README's commands: makes .venv (Python 3 with fmpy and the test tools) if it
# is missing or incomplete, and sets PY to its interpreter.
#
#   source fmu-pack/python-env.sh              # sets it up now (if needed)
#   source fmu-pack/python-env.sh --background # starts the set-up and returns at once: the
#   ...                                        # cargo build runs meanwhile (pip mostly waits on
#   python_env_wait                            # the network); this waits for it, or fails
#
# pip's own lines are shown (prefixed "[venv]"), so the minute or so of downloads is not silent.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY="$VENV/bin/python"
PYTHON_ENV_PID=""
python_env_ready() {
    "$PY" -c "import fmpy, numpy, matplotlib, pytest, lxml, xdist, pandas, pyarrow, tqdm, distributed, libcosimpy" 2>/dev/null
}
python_env_setup() {
    # A subshell with pipefail: a pip that fails fails the set-up, whatever sed does.
    (
        set -eo pipefail
        echo "setting up the Python environment in $VENV (packages of tests/requirements.txt)"
        [ -x "$PY" ] || python3 -m venv "$VENV"
        "$PY" -m pip install --progress-bar off --upgrade pip 2>&1 | sed -u 's/^/  [venv] /'
        "$PY" -m pip install --progress-bar off -r "$ROOT/tests/requirements.txt" 2>&1 | sed -u 's/^/  [venv] /'
        echo "Python environment ready in $VENV"
    )
}
python_env_wait() {
    if [ -n "$PYTHON_ENV_PID" ]; then
        if ! wait "$PYTHON_ENV_PID"; then
            echo "setting up the Python environment in $VENV failed (see the [venv] lines above)" >&2
            return 1
        fi
        PYTHON_ENV_PID=""
    fi
}
if ! python_env_ready; then
    if [ "${1:-}" = "--background" ]; then
        python_env_setup &
        PYTHON_ENV_PID=$!
    else
        python_env_setup
    fi
fi
