#!/usr/bin/env bash
# Builds the three FMUs into dist/ and runs each default experiment through fmpy, writing a
# CSV of every output and a PNG plot per FMU into results/ (or the folder given as $1), with
# the elastic thread figures (stiffness against load, load share per thread) and seed 002's case
# matrix of the inverted screw (case_matrix.csv/.md and InvertedRollerScrew_case_matrix.png).
# The plots are then packed into each FMU's documentation/.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/python-env.sh"
cd "$ROOT"
RESULTS="${1:-results}"
cargo run --release -q -p fmu-pack -- dist
cargo run --release -q -p fmu-pack -- figures "$RESULTS"
"$PY" fmu-pack/experiments.py dist "$RESULTS"
"$PY" fmu-pack/case_matrix.py dist "$RESULTS"
cargo run --release -q -p fmu-pack -- dist --no-build --assets "$RESULTS"
echo "FMUs in $ROOT/dist, results and plots in $(cd "$RESULTS" && pwd)"
