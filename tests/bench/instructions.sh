#!/usr/bin/env bash
# Instructions per right-hand-side evaluation (valgrind's count: noise cannot move it) of the
# cases of the rhs bench (tests/bench/rhs.rs), printed as a table.
#
#   tests/bench/instructions.sh [case ...]     (default: inv1 inv2 std1 std2 two1 two2)
#
# Each case is run twice under callgrind with collection only inside Simulation::rhs_loop,
# with N1 and N2 evaluations (one repeat each); the count per evaluation is the difference
# over N2 - N1, so the 16 single evaluations the bench adds for its derivative check and any
# per-call cost cancel. The states come from RHS_BENCH_STATES (default target/rhs-states, the
# bench computes them on its first run and then reads them bit for bit, so no stepping runs
# under valgrind and the same states serve before and after a change of the code); the bench
# also compares the derivatives there bit for bit with those it stored on its first run
# (last column).
#
# Environment: N1, N2 (default 200, 1200), RHS_BENCH_STATES.
set -euo pipefail
cd "$(dirname "$0")/../.."
N1=${N1:-200}
N2=${N2:-1200}
export RHS_BENCH_STATES=${RHS_BENCH_STATES:-$PWD/target/rhs-states}
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(inv1 inv2 std1 std2 two1 two2)

# The bench binary with symbols (callgrind's toggle needs the function's name).
bin=$(CARGO_PROFILE_BENCH_STRIP=none CARGO_PROFILE_BENCH_DEBUG=line-tables-only \
    cargo bench --bench rhs --no-run --message-format=json 2>/dev/null |
    python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "rhs" and m.get("executable"):
        print(m["executable"])')
[ -x "$bin" ] || { echo "no bench binary" >&2; exit 1; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

count() { # case evaluations -> Ir inside rhs_loop; the bench's own line goes to $out/$1.$2.txt
    RHS_BENCH_CASES=$1 RHS_BENCH_EVALS=$2 RHS_BENCH_REPEATS=1 \
        valgrind --tool=callgrind --toggle-collect='*rhs_loop*' \
        --callgrind-out-file="$out/cg.$1.$2" "$bin" >"$out/$1.$2.txt" 2>/dev/null
    callgrind_annotate "$out/cg.$1.$2" 2>/dev/null |
        awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}'
}

printf '%-5s %12s  %s\n' case "Ir per eval" "derivatives (against $RHS_BENCH_STATES)"
for c in "${cases[@]}"; do
    # States first (outside valgrind) when they are not stored yet.
    [ -f "$RHS_BENCH_STATES/$c.txt" ] ||
        RHS_BENCH_CASES=$c RHS_BENCH_EVALS=1 RHS_BENCH_REPEATS=1 "$bin" >/dev/null
    a=$(count "$c" "$N1")
    b=$(count "$c" "$N2")
    check=$(awk -v c="$c" '$1 == c {for (i = 9; i <= NF; i++) printf "%s ", $i}' "$out/$c.$N2.txt")
    printf '%-5s %12.0f  %s\n' "$c" "$(echo "($b - $a) / ($N2 - $N1)" | bc -l)" "$check"
done
