#!/usr/bin/env bash
# The README's first command. Builds the seven FMUs (the three roller screws, the GearPair, the
# ServoMotor, the PositionController and the LoadProfile) into dist/, runs each one's default
# experiment through fmpy, writing a CSV of every output (units in the header) and a PNG plot
# per FMU into results/ (or the folder given as the last argument), with the elastic thread
# figures of the three roller screw designs (stiffness against load, load share per thread),
# and packs the FMUs again with their plots. The Python environment (.venv) is set up while
# cargo builds, if it is missing. A few minutes on a fresh clone; nothing tracked is written.
#
#   bash fmu-pack/run-experiments.sh [RESULTS]          # the quick run above
#   bash fmu-pack/run-experiments.sh --full [RESULTS]   # the whole study, about 20 min
#
# --full adds, after the default experiments: the case matrix of the inverted screw from the
# Inverted Comprehensive paper's Table 4 (case_matrix.csv/.md, InvertedRollerScrew_case_matrix.png,
# and the ratings, stiffness and life a catalogue lists, catalogue.md/.json;
# the papers' short names: fmu-pack/doc/references.md), the efficiency study (efficiency.md/.json,
# efficiency_lead.png), the transmission-error budget (te_budget.md/.json, <id>_te_accuracy.png),
# the Coupled Excitation paper's nonlinear study on the GearPair and standard FMUs (nonlinear_study.json,
# GearPair_*.png, RollerScrew_gear_dte.png, Parquet tables), the servo motor's sizing against the
# inverted screw (servo_sizing.json) and the closed-loop co-simulation of the servo axis
# (ServoAxis.ssp, closed_loop.csv/.png/.json, the communication-step stability study). Then it
# publishes the run: the numbers the README and the documentation quote are rewritten from it
# (blocks between <!-- generated:begin/end --> markers), the validation page and the plots
# copied into fmu-pack/doc/ (they change only where a model figure changed: the runs' wall
# times stay in the results folder); finally the FMUs are packed again with their plots.
# Prints a line per stage and per FMU or case simulated.
set -euo pipefail
FULL=0
if [ "${1:-}" = "--full" ]; then FULL=1; shift; fi
source "$(dirname "${BASH_SOURCE[0]}")/python-env.sh" --background
cd "$ROOT"
RESULTS="${1:-results}"
N=$([ "$FULL" = 1 ] && echo 11 || echo 5)
stage() { echo "== [$1/$N] $2 ($SECONDS s so far)"; }
stage 1 "building the library and packing dist/*.fmu (cargo; a first build takes a few minutes)"
cargo run --release -p fmu-pack -- dist
stage 2 "thread figures of the default designs (stiffness, load shares, buckling) -> $RESULTS"
cargo run --release -q -p fmu-pack -- figures "$RESULTS"
python_env_wait
stage 3 "default experiment of each FMU through fmpy -> $RESULTS"
"$PY" fmu-pack/experiments.py dist "$RESULTS"
if [ "$FULL" = 0 ]; then
    stage 4 "accuracy classes P1/P3/P5 as a tolerance analysis, a small Monte Carlo (6 lumped draws per class; --full: 200, and 5 at roller level)"
    "$PY" fmu-pack/tolerance.py dist "$RESULTS" --draws 6 --roller-draws 0
fi
if [ "$FULL" = 1 ]; then
    stage 4 "the Inverted Comprehensive paper's case matrix, the other mechanisms' kinematics, the figures a catalogue lists"
    "$PY" fmu-pack/case_matrix.py dist "$RESULTS"
    "$PY" fmu-pack/catalogue.py dist "$RESULTS"
    stage 5 "efficiency of the three designs from the flank friction, and a lead sweep"
    "$PY" fmu-pack/efficiency.py dist "$RESULTS"
    stage 6 "transmission-error budget: each source, both geometries, 300/1200 rpm, 5/20 kN"
    "$PY" fmu-pack/te_budget.py dist "$RESULTS"
    stage 7 "accuracy classes P1/P3/P5 as a tolerance analysis: a Monte Carlo of 200 lumped and 5 roller-level draws per class, both designs, on two worker processes"
    "$PY" fmu-pack/tolerance.py dist "$RESULTS"
    stage 8 "the Coupled Excitation paper's nonlinear study: GearPair bifurcation, responses, basins; roller gear DTE of the standard FMU"
    "$PY" fmu-pack/nonlinear_study.py dist "$RESULTS"
    stage 9 "closed-loop co-simulation: the servo motor's sizing, the servo axis through its SSP (fmpy and the master), energy balance, variable step, step limits"
    "$PY" fmu-pack/servo_sizing.py dist "$RESULTS"
    "$PY" fmu-pack/closed_loop.py "$RESULTS" --fmu-dir dist
    stage 10 "publishing the run into README.md and fmu-pack/doc/"
    "$PY" fmu-pack/experiments.py --publish "$RESULTS"
    "$PY" fmu-pack/tolerance.py --publish "$RESULTS"
    "$PY" fmu-pack/catalogue.py --publish "$RESULTS"
    "$PY" fmu-pack/nonlinear_study.py --publish "$RESULTS"
    "$PY" fmu-pack/servo_sizing.py dist "$RESULTS" --publish
    "$PY" fmu-pack/closed_loop.py "$RESULTS" --fmu-dir dist --from-results --publish README.md
fi
stage "$N" "packing the FMUs with their documentation and plots"
cargo run --release -q -p fmu-pack -- dist --no-build --assets "$RESULTS"
echo "FMUs in $ROOT/dist, results and plots in $(cd "$RESULTS" && pwd) ($SECONDS s in all)"
if [ "$FULL" = 0 ]; then
    echo "the whole study (case matrix, efficiency, TE budget, nonlinear study, closed loop): bash fmu-pack/run-experiments.sh --full"
fi
