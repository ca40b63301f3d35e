#!/usr/bin/env bash
# Build the rotorsim FMUs: every model `fmu-tool list` prints, each as an
# FMI 2.0 and an FMI 3.0 archive (co-simulation; Model Exchange too where the
# model has it), and every SSP system `fmu-tool systems` prints:
#   target/fmu/fmi2/<Model>.fmu   (binaries/linux64/<Model>.so)
#   target/fmu/fmi3/<Model>.fmu   (binaries/x86_64-linux/<Model>.so)
#   target/fmu/<System>.ssp       (SystemStructure.ssd, resources/: FMI 2.0 FMUs, .ssv)
# Steps: cargo builds the root package (its build.rs writes the model
# descriptions from the variable tables to target/fmu/xml/), the FMU cdylib
# and fmu-tool (the model list, reference results, index.html); this script
# packs them. See docs/fmu.md.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"

# The test command's build selection (scripts/test-all.sh): after it nothing is
# rebuilt. A narrower `-p` selection, or one without the tests (whose
# dev-dependencies turn on more features), unifies the dependencies' features
# differently and recompiles them (about 2 min here).
BUILD=(cargo build --release --workspace --lib --bins --tests --examples)
"${BUILD[@]}"
LIB="$TARGET/release/librotorsim_fmu.so"
TOOL="$TARGET/release/fmu-tool"
MODELS="$("$TOOL" list)"
for model in $MODELS; do
  if [ ! -f "$TARGET/fmu/xml/fmi3/$model.xml" ]; then
    touch build.rs   # descriptions deleted: make cargo re-run build.rs
    "${BUILD[@]}"
    break
  fi
done

# zip the contents of directory $1 into archive $2 (forward slashes, sorted)
zipdir() {
  python3 - "$1" "$2" <<'PY'
import os, sys, zipfile
src, dst = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as z:
    for root, _, files in os.walk(src):
        for f in sorted(files):
            p = os.path.join(root, f)
            z.write(p, os.path.relpath(p, src).replace(os.sep, "/"))
PY
}

STAGE="$TARGET/fmu/stage"
rm -rf "$STAGE"

for ver in fmi2 fmi3; do
  if [ "$ver" = fmi2 ]; then plat=linux64; else plat=x86_64-linux; fi
  mkdir -p "$TARGET/fmu/$ver"
  for model in $MODELS; do
    d="$STAGE/$ver/$model"
    mkdir -p "$d/binaries/$plat" "$d/documentation"
    cp "$TARGET/fmu/xml/$ver/$model.xml" "$d/modelDescription.xml"
    cp "$LIB" "$d/binaries/$plat/$model.so"
    "$TOOL" reference "$model" "$d/documentation/reference.csv"
    "$TOOL" index "$model" "$ver" "$d/documentation/index.html"
    zipdir "$d" "$TARGET/fmu/$ver/$model.fmu"
    echo "packaged $TARGET/fmu/$ver/$model.fmu"
  done
done

for sys in $("$TOOL" systems); do
  d="$STAGE/ssp/$sys"
  mkdir -p "$d"
  "$TOOL" ssp "$sys" "$d" | while read -r model path; do
    cp "$TARGET/fmu/fmi2/$model.fmu" "$d/$path"
  done
  zipdir "$d" "$TARGET/fmu/$sys.ssp"
  echo "packaged $TARGET/fmu/$sys.ssp"
done
