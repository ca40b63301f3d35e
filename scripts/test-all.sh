#!/usr/bin/env bash
# Every test of rotorsim, from a fresh clone: system packages, the pinned Python
# clients, the Rust tests, the FMU packaging and the Python client tests.
set -euo pipefail
cd "$(dirname "$0")/.."

# 1. Debian packages: libtbb12 (ecospy), libclang-dev (bindgen for the `fmi` importer crate),
#    chromium (tests/html_pages.rs renders every HTML page headless).
if command -v apt-get >/dev/null 2>&1; then
  need=""
  for p in libtbb12 libclang-dev chromium; do dpkg -s "$p" >/dev/null 2>&1 || need="$need $p"; done
  if [ -n "$need" ]; then
    SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $need
  fi
fi

# 2. Python virtual environment with pinned clients. The venv itself is created
#    first, so that every cargo step below sees the same Python on PATH (PyO3's
#    build script reads it; a different one would rebuild the Python module's
#    crates). Its packages install (mostly download) while step 3 compiles, at
#    the lowest CPU priority so that the compiler keeps both cores; the log is
#    printed when it is waited for. `--no-compile`: Python compiles a module when
#    it is first imported; compiling all of them at install (Ray, pandas, pyarrow
#    …) took the install 35 s of user CPU against 14 s without (download cache
#    warm), almost all for modules no test imports.
venv_log=$(mktemp)
campaigns_log=$(mktemp)
cleanup() {
  # the background jobs, and the rotorsim runs the campaigns' test has started
  if [ -n "${campaigns_pid:-}" ]; then
    pkill -P "$campaigns_pid" 2>/dev/null || true
  fi
  kill "${venv_pid:-}" "${campaigns_pid:-}" 2>/dev/null || true
  rm -f "$venv_log" "$campaigns_log"
}
trap cleanup EXIT
venv_pid=""
campaigns_pid=""
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import fmpy, libcosimpy, ecospy, pymavlink, mavsdk, pytest, xdist, numpy, pandas, pyarrow, gymnasium, ray, maturin" 2>/dev/null; then
  python3 -m venv .venv
  nice -n 19 bash -c '
    .venv/bin/pip install -q --no-compile --upgrade pip
    .venv/bin/pip install -q --no-compile -r tests/python/requirements.txt
  ' >"$venv_log" 2>&1 &
  venv_pid=$!
fi
export PATH="$PWD/.venv/bin:$PATH"

# 3. Rust: formatting first; then the CLI and the published campaign sections'
#    test (tests/published_campaigns.rs: about 10 CPU-minutes, 5.3 minutes alone),
#    which run in the background at idle priority (SCHED_IDLE) from here to step 6,
#    on whatever CPU the lints, the builds and the other tests leave (most of the
#    Python tests wait on a bridge flying in real time). Its test binary is run
#    directly, since `cargo test` would hold the build directory's lock against the
#    builds below; the other tests skip it. Then the lints (any warning fails), the
#    build of everything the tests run (the criterion benchmarks are linted, and so
#    type-checked, by clippy, but not built: nothing here runs them) and every other
#    Rust test; then the behaviour fingerprint. `--workspace` everywhere, so that
#    every step builds the same units.
cargo fmt --all --check
campaigns_test=campaign_sections_of_results_md_are_what_sweep_and_claims_write_today
campaigns_bin=$(cargo test --release --workspace --test published_campaigns --no-run 2>&1 |
  tee /dev/stderr | sed -n 's/^ *Executable tests\/published_campaigns\.rs (\(.*\))$/\1/p')
[ -x "$campaigns_bin" ] || { echo "tests/published_campaigns.rs was not built" >&2; exit 1; }
idle="nice -n 19"
command -v chrt >/dev/null 2>&1 && chrt --idle 0 true 2>/dev/null && idle="chrt --idle 0"
$idle "$campaigns_bin" --exact "$campaigns_test" >"$campaigns_log" 2>&1 &
campaigns_pid=$!
cargo clippy --release --workspace --all-targets -- -D warnings
cargo build --release --workspace --lib --bins --tests --examples
if [ -n "$venv_pid" ] && ! wait "$venv_pid"; then
  cat "$venv_log"
  echo "installing the Python packages into .venv failed" >&2
  exit 1
fi
cat "$venv_log"
cargo test --release --workspace -- --skip "$campaigns_test"
# (the comparison's part of the fingerprint is checked by tests/compare_cli.rs above)
scripts/behaviour-hashes.sh --no-compare

# 4. Packaging steps the Python tests use: the FMUs into target/fmu/ (first: its
#    build is the one above, so nothing is rebuilt), then the Python module
#    `rotorsim` as an abi3 wheel (maturin, which builds its own variant of the
#    crates), installed into the venv.
# FMU-PACKAGE-HOOK
[ -x scripts/package-fmus.sh ] && scripts/package-fmus.sh
.venv/bin/maturin build --release -m python/Cargo.toml -o target/wheels
.venv/bin/pip install -q --force-reinstall --no-deps target/wheels/rotorsim-*-abi3-*.whl

# 5. Python client tests (fmpy, libcosimpy, ecospy, pymavlink, MAVSDK, MAVProxy,
#    the rotorsim module with gymnasium and a local Ray instance). Eight workers
#    (pytest-xdist) on the two cores: most of these tests wait on a bridge flying in
#    real time or on a client's timeout (with four, the cores were idle 58 % of the
#    time). Every test starts its own servers on free loopback ports, so they do not meet.
if ls tests/python/test_*.py >/dev/null 2>&1; then
  .venv/bin/python -m pytest -q -n 8 tests/python
fi
# The published campaign sections, started in step 3: waited for before step 6
# rebuilds the rotorsim binary they run.
campaigns_ok=0
wait "$campaigns_pid" || campaigns_ok=$?
campaigns_pid=""
cat "$campaigns_log"
if [ "$campaigns_ok" != 0 ]; then
  echo "tests/published_campaigns.rs failed" >&2
  exit 1
fi
# 6. A controller is one file plus one registry line: the feature-gated test
#    controller is found by every front end. Last, because it rebuilds the
#    binaries with the extra controller; a later plain build rebuilds them without.
#    `--workspace` keeps the dependencies' features as in the build above, so only
#    the workspace crates are rebuilt.
cargo test --release --workspace --features rotorsim/dummy-controller --test dummy_controller
echo "all tests passed"
