#!/usr/bin/env bash
# Runs every test: the lint gates (rustfmt, clippy, rustdoc), cargo's tests (physics,
# in-process FMI calls), then builds the FMUs and runs the pytest suite through fmpy and
# through a second importer (the fmi crate). Installs what it needs: the Python environment
# in .venv and, as root, Debian's libclang-dev for the fmi crate's bindgen.
set -euo pipefail
# The Python environment is set up (if missing) while the lint gates and cargo run; pytest waits for it.
source "$(dirname "${BASH_SOURCE[0]}")/../fmu-pack/python-env.sh" --background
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
# The second importer (tests/fmi-crate-importer, a cargo project of its own, built in the dev
# profile into its own target folder) has nothing to wait for: it builds in the background,
# at low priority, filling the cores the steps below leave idle (rustdoc and the big crates'
# front ends run on one core, the last long unit tests too). Its test's fixture runs the same
# cargo build, which waits for this one's lock and then finds it done.
IMPORTER_LOG="$ROOT/target/fmi-crate-importer-build.log"
mkdir -p "$ROOT/target"
echo "building the fmi crate importer in the background (log: target/fmi-crate-importer-build.log)"
CARGO_TARGET_DIR="$ROOT/tests/fmi-crate-importer/target" nice -n 10 \
    cargo build -q --manifest-path tests/fmi-crate-importer/Cargo.toml >"$IMPORTER_LOG" 2>&1 &
IMPORTER_BUILD=$!
# A step below that fails ends this script: end the background build with it.
trap 'kill "$IMPORTER_BUILD" 2>/dev/null || true' EXIT
# Lint gates, before the tests: formatting, clippy's lints and rustdoc's (broken intra-doc
# links) are errors. Release profile, as the build below, so clippy and rustdoc reuse its
# build scripts' runs (the generated variable tables) and proc macros.
echo "cargo fmt --all --check"
cargo fmt --all --check
echo "cargo clippy --release --workspace --all-targets -- -D warnings"
cargo clippy --release --workspace --all-targets -- -D warnings
echo "RUSTDOCFLAGS=\"-D warnings\" cargo doc --release --no-deps --workspace"
RUSTDOCFLAGS="-D warnings" cargo doc --release --no-deps --workspace
# One build serves both: the release profile is what the FMUs ship, and cargo resolves the
# same features for the workspace's tests as for fmu-pack, so packing rebuilds nothing.
cargo test --release --workspace
# The FMUs under test go to their own folder: dist/ (with the documentation plots that
# fmu-pack/run-experiments.sh packs) is left alone.
export FMU_DIR="$ROOT/target/test-fmus"
cargo run --release -p fmu-pack -- "$FMU_DIR"
python_env_wait
# Two workers (the fmi crate importer's build on one overlaps the simulations on the other);
# tests that share a module fixture carry an xdist_group, so it runs once. -v: a line per test
# as it ends (the long ones take a minute or two); -rs: the reason of each skip.
echo "pytest: $(ls tests/test_*.py | wc -l) files on 2 workers, a line per test as it ends"
export PYTEST_RUNNING_DIR="$ROOT/target/pytest-running"
rm -rf "$PYTEST_RUNNING_DIR" && mkdir -p "$PYTEST_RUNNING_DIR"
# Every 50 s, the tests still running (tests/conftest.py names them), so no minute is silent.
( n=0; while sleep 5; do
      n=$((n + 5)); [ $((n % 50)) = 0 ] || continue
      running=$(cat "$PYTEST_RUNNING_DIR"/* 2>/dev/null | tr '\n' ' ')
      [ -z "$running" ] || echo "  ... still running: $running"
  done ) &
HEARTBEAT=$!
trap 'kill "$IMPORTER_BUILD" "$HEARTBEAT" 2>/dev/null || true' EXIT
"$PY" -m pytest tests -v -rs -n 2 --dist loadgroup --durations=10
kill "$HEARTBEAT" 2>/dev/null || true
# The background build ended before its test ran (the fixture waited for it); collect it.
wait "$IMPORTER_BUILD" || true
