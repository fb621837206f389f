#!/usr/bin/env bash
# Runs every test: cargo's (physics, in-process FMI calls), then builds the FMUs and runs the
# pytest suite through fmpy and through a second importer (the fmi crate). Installs what it
# needs: the Python environment in .venv and, as root, Debian's libclang-dev for the fmi
# crate's bindgen.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../fmu-pack/python-env.sh"
cd "$ROOT"
if ! dpkg -s libclang-dev >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then
        echo "installing libclang-dev (bindgen of the fmi crate importer)"
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev >/dev/null
    else
        echo "libclang-dev is missing: run 'sudo apt-get install libclang-dev' first" >&2
        exit 1
    fi
fi
cargo test --workspace
cargo run --release -q -p fmu-pack -- dist
"$PY" -m pytest tests -q
