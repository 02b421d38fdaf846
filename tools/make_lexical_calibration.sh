#!/bin/sh
# Regenerates data/calibration/lexical.json, the calibration that
# `openplace query` uses by default with the lexical encoder: 30 synthetic
# one-floor buildings (seeds 101-130, 6-18 rooms, scanner sampling), maps
# built with segmentation (`openplace build`, default options), calibrated on
# the instruction bank data/instructions/. Held-out buildings for
# `openplace eval select` use other seeds (tools/eval_select.sh).
#   sh tools/make_lexical_calibration.sh [BUILD_DIR]
set -eu
BUILD=${1:-build}
OP="$BUILD/openplace"
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-calibration}
mkdir -p "$WORK"
maps=""
truth=""
for seed in $(seq 101 130); do
  rooms=$((6 + seed % 13))
  "$OP" synth --quiet --seed "$seed" --rooms-per-floor "$rooms" --points $((rooms * 60000)) --out "$WORK/b$seed"
  "$OP" build --quiet "$WORK/b$seed/scan.ply" --no-snapshots --out "$WORK/m$seed"
  maps="$maps $WORK/m$seed"
  truth="$truth $WORK/b$seed/truth.json"
done
# shellcheck disable=SC2086
"$OP" calibrate --maps $maps --truth $truth --instructions data/instructions --seed 1 \
  --out data/calibration/lexical.json
