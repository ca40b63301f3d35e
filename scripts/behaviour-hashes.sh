#!/usr/bin/env bash
# Behaviour fingerprint of rotorsim: sha256 of the seed000 trace, of the generated
# comparison (docs/results.md as `compare` writes it; it holds no wall times) and of
# the TRMS identification summary. A refactoring must leave all three unchanged.
# They hold on the platform named in the file's first line (`rotorsim --version`):
# another math library code path changes the last bits (src/platform.rs).
#
#   scripts/behaviour-hashes.sh           check against tests/golden/behaviour.sha256
#   scripts/behaviour-hashes.sh --record  rewrite that file (a deliberate change of
#                                         behaviour; say why in the commit message)
#   scripts/behaviour-hashes.sh --no-compare
#                                         check the trace and identification only: the
#                                         test command does this, because its test
#                                         compare_cli::committed_results_md_is_what_compare_produces_today
#                                         already runs the full comparison and checks it
#                                         against docs/results.md line for line
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/rotorsim
[ -x "$bin" ] || cargo build --release --bin rotorsim
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

files="sim/trace.csv results.md identify.json"
"$bin" simulate --out "$tmp/sim" >/dev/null
if [ "${1:-}" = "--no-compare" ]; then
  files="sim/trace.csv identify.json"
else
  "$bin" compare --results "$tmp/results.md" --out "$tmp/compare" >/dev/null
fi
"$bin" identify --json --out "$tmp/identify" >"$tmp/identify.json"

platform=$("$bin" --version | sed -n 's/^platform: //p')
{ echo "# platform: $platform"; ( cd "$tmp" && sha256sum $files ); } >"$tmp/now.sha256"
golden=tests/golden/behaviour.sha256
recorded=$(sed -n 's/^# platform: //p' "$golden")
if [ "${1:-}" = "--no-compare" ]; then
  grep -v ' results.md$' "$golden" >"$tmp/golden" && golden="$tmp/golden"
fi
if [ "${1:-}" = "--record" ]; then
  cp "$tmp/now.sha256" "$golden"
  cat "$golden"
  exit 0
fi
if ! diff -u "$golden" "$tmp/now.sha256"; then
  if [ "$platform" != "$recorded" ]; then
    echo "the hashes were recorded on another platform: '$recorded'; this is '$platform'." >&2
    echo "Another math library code path changes the last bits of the trace and the fits, and" >&2
    echo "the crash times of diverging runs (README, \"Reproducing the results\"): compare the" >&2
    echo "fingerprint on the recorded platform, or record one for this platform in a local copy." >&2
  else
    echo "behaviour changed: the hashes above differ from $golden" >&2
    echo "(if the change is deliberate, run $0 --record and say why in the commit)" >&2
  fi
  exit 1
fi
echo "behaviour hashes match tests/golden/behaviour.sha256 ($files; $platform)"
