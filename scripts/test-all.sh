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
#    printed when it is waited for.
venv_log=$(mktemp)
trap 'kill "${venv_pid:-}" 2>/dev/null || true; rm -f "$venv_log"' EXIT
venv_pid=""
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import fmpy, libcosimpy, ecospy, pymavlink, mavsdk, pytest, xdist, numpy, pandas, pyarrow, gymnasium, ray, maturin" 2>/dev/null; then
  python3 -m venv .venv
  nice -n 19 bash -c '
    .venv/bin/pip install -q --upgrade pip
    .venv/bin/pip install -q -r tests/python/requirements.txt
  ' >"$venv_log" 2>&1 &
  venv_pid=$!
fi
export PATH="$PWD/.venv/bin:$PATH"

# 3. Rust: formatting and lints first (any warning fails), then build everything
#    in release and run every Rust test; then the behaviour fingerprint.
cargo fmt --all --check
cargo clippy --release --workspace --all-targets -- -D warnings
cargo build --release --workspace --all-targets
if [ -n "$venv_pid" ] && ! wait "$venv_pid"; then
  cat "$venv_log"
  echo "installing the Python packages into .venv failed" >&2
  exit 1
fi
cat "$venv_log"
cargo test --release --workspace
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
#    the rotorsim module with gymnasium and a local Ray instance). Four workers
#    (pytest-xdist) on the two cores: most of these tests wait on a bridge flying in
#    real time or on a client's timeout, so four keep both cores busy. Every test
#    starts its own servers on free loopback ports, so they do not meet.
if ls tests/python/test_*.py >/dev/null 2>&1; then
  .venv/bin/python -m pytest -q -n 4 tests/python
fi
# 6. A controller is one file plus one registry line: the feature-gated test
#    controller is found by every front end. Last, because it rebuilds the
#    binaries with the extra controller; a later plain build rebuilds them without.
#    `--workspace` keeps the dependencies' features as in the build above, so only
#    the workspace crates are rebuilt.
cargo test --release --workspace --features rotorsim/dummy-controller --test dummy_controller
echo "all tests passed"
