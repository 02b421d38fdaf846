#!/bin/sh
# Held-out evaluation of the Select stage (the tables of docs/SELECTION.md):
# 15 synthetic buildings with seeds 201-215 (not used by the calibration) and
# the "test" instructions (not used either), `openplace eval select` with a
# calibration for each coverage; writes eval-select[-shape]-<coverage>/alpha_sweep.{csv,png}.
#   sh tools/eval_select.sh [BUILD_DIR] [labelled|shape] [CALIBRATION]
set -eu
BUILD=${1:-build}
KIND=${2:-labelled}
if [ "$KIND" = shape ]; then args="--ignore-labels"; suffix="-shape"; else args=""; suffix=""; fi
CAL=${3:-data/calibration/lexical$suffix.json}
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-eval-select}
lists=$(BUILD_ARGS="$args" SUFFIX="$suffix" sh "$(dirname "$0")/synthetic_maps.sh" "$BUILD" 201 215 "$WORK")
maps=$(echo "$lists" | sed -n 's/^maps://p')
truth=$(echo "$lists" | sed -n 's/^truth://p')
for coverage in any all; do
  # shellcheck disable=SC2086
  "$BUILD/openplace" eval select --maps $maps --truth $truth --instructions data/instructions --instruction-split test \
    --coverage $coverage --calibration "$CAL" --out "eval-select$suffix-$coverage"
done
