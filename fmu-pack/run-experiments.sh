#!/usr/bin/env bash
# Builds the three FMUs into dist/ and runs each default experiment through fmpy, writing a
# CSV of every output and a PNG plot per FMU into results/ (or the folder given as $1), with
# the elastic thread figures (stiffness against load, load share per thread) and seed 002's case
# matrix of the inverted screw (case_matrix.csv/.md and InvertedRollerScrew_case_matrix.png)
# the efficiency study (efficiency.md/.json, efficiency_lead.png) and the transmission-error
# budget (te_budget.md/.json, <id>_te_accuracy.png), and seed 000's nonlinear study on the
# GearPair and standard FMUs (nonlinear_study.json, GearPair_*.png, RollerScrew_gear_dte.png,
# Parquet tables), the servo motor's sizing against the inverted screw (servo_sizing.json) and the
# closed-loop co-simulation of the servo axis (controller, motor, inverted screw, load profile:
# ServoAxis.ssp, closed_loop.csv/.png/.json, the communication-step stability study).
# Then publishes the run: the numbers the README and the documentation quote are rewritten
# from it (blocks between <!-- generated:begin/end --> markers), the validation page and the
# plots copied into fmu-pack/doc/; finally the FMUs are packed again with their documentation.
# Prints a line per stage and per FMU or case simulated.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/python-env.sh"
cd "$ROOT"
RESULTS="${1:-results}"
stage() { echo "== [$1/10] $2 ($SECONDS s so far)"; }
stage 1 "building the library and packing dist/*.fmu (cargo; the first build takes longest)"
cargo run --release -q -p fmu-pack -- dist
stage 2 "thread figures of the default designs (stiffness, load shares, buckling) -> $RESULTS"
cargo run --release -q -p fmu-pack -- figures "$RESULTS"
stage 3 "default experiment of each FMU through fmpy"
"$PY" fmu-pack/experiments.py dist "$RESULTS"
stage 4 "seed 002's case matrix and the other mechanisms' kinematics"
"$PY" fmu-pack/case_matrix.py dist "$RESULTS"
stage 5 "efficiency of the three designs from the flank friction, and a lead sweep"
"$PY" fmu-pack/efficiency.py dist "$RESULTS"
stage 6 "transmission-error budget: each source, both geometries, 300/1200 rpm, 5/20 kN"
"$PY" fmu-pack/te_budget.py dist "$RESULTS"
stage 7 "seed 000's nonlinear study: GearPair bifurcation, responses, basins; roller gear DTE of the standard FMU"
"$PY" fmu-pack/nonlinear_study.py dist "$RESULTS"
stage 8 "closed-loop co-simulation: the servo motor's sizing, the servo axis through its SSP (fmpy and the master), energy balance, variable step, step limits"
"$PY" fmu-pack/servo_sizing.py dist "$RESULTS"
"$PY" fmu-pack/closed_loop.py "$RESULTS" --fmu-dir dist
stage 9 "publishing the run into README.md and fmu-pack/doc/"
"$PY" fmu-pack/experiments.py --publish "$RESULTS"
"$PY" fmu-pack/nonlinear_study.py --publish "$RESULTS"
"$PY" fmu-pack/servo_sizing.py dist "$RESULTS" --publish
"$PY" fmu-pack/closed_loop.py "$RESULTS" --fmu-dir dist --from-results --publish README.md
stage 10 "packing the FMUs with their documentation and plots"
cargo run --release -q -p fmu-pack -- dist --no-build --assets "$RESULTS"
echo "FMUs in $ROOT/dist, results and plots in $(cd "$RESULTS" && pwd) ($SECONDS s in all)"
