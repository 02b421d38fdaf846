#!/bin/sh
# Regenerates data/calibration/lexical.json, the calibration that
# `openplace query` uses by default with the lexical encoder: 30 synthetic
# buildings (seeds 101-130, tools/synthetic_maps.sh) calibrated on the
# instruction bank data/instructions/. Held-out evaluation uses other seeds
# (tools/eval_select.sh).
#   sh tools/make_lexical_calibration.sh [BUILD_DIR]
set -eu
BUILD=${1:-build}
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-calibration}
lists=$(sh "$(dirname "$0")/synthetic_maps.sh" "$BUILD" 101 130 "$WORK")
maps=$(echo "$lists" | sed -n 's/^maps://p')
truth=$(echo "$lists" | sed -n 's/^truth://p')
# shellcheck disable=SC2086
"$BUILD/openplace" calibrate --maps $maps --truth $truth --instructions data/instructions --seed 1 \
  --out data/calibration/lexical.json
