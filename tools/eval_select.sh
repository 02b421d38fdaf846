#!/bin/sh
# Held-out evaluation of the Select stage (the tables of docs/SELECTION.md):
# 15 synthetic buildings with seeds 201-215 (not used by the calibration),
# `openplace eval select` with the shipped calibration; writes
# eval-select/alpha_sweep.{csv,png}.
#   sh tools/eval_select.sh [BUILD_DIR] [CALIBRATION]
set -eu
BUILD=${1:-build}
CAL=${2:-data/calibration/lexical.json}
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-eval-select}
lists=$(sh "$(dirname "$0")/synthetic_maps.sh" "$BUILD" 201 215 "$WORK")
maps=$(echo "$lists" | sed -n 's/^maps://p')
truth=$(echo "$lists" | sed -n 's/^truth://p')
# shellcheck disable=SC2086
"$BUILD/openplace" eval select --maps $maps --truth $truth --instructions data/instructions --calibration "$CAL" \
  --out eval-select
