#!/bin/sh
# Regenerates the calibrations that `openplace query` uses by default with
# the lexical encoder, from 30 synthetic buildings (seeds 101-130,
# tools/synthetic_maps.sh) and the "fit" instructions of data/instructions/
# (every fourth instruction of each file is kept for evaluation):
#   data/calibration/lexical.json        labelled scans: rooms typed from views and shape
#   data/calibration/lexical-shape.json  unlabelled scans and 2D maps: rooms typed from shape alone
# Held-out evaluation uses other seeds and the "test" instructions (tools/eval_select.sh).
#   sh tools/make_lexical_calibration.sh [BUILD_DIR]
set -eu
BUILD=${1:-build}
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-calibration}
for kind in labelled shape; do
  if [ "$kind" = shape ]; then args="--ignore-labels"; suffix="-shape"; else args=""; suffix=""; fi
  lists=$(BUILD_ARGS="$args" SUFFIX="$suffix" sh "$(dirname "$0")/synthetic_maps.sh" "$BUILD" 101 130 "$WORK")
  maps=$(echo "$lists" | sed -n 's/^maps://p')
  truth=$(echo "$lists" | sed -n 's/^truth://p')
  # shellcheck disable=SC2086
  "$BUILD/openplace" calibrate --maps $maps --truth $truth --instructions data/instructions --instruction-split fit \
    --seed 1 ${CALIBRATE_ARGS:-} --out "data/calibration/lexical$suffix.json"
done
