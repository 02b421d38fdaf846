#!/bin/sh
# Held-out evaluation of the Select stage (the tables of docs/SELECTION.md):
# 15 synthetic buildings with seeds 201-215 (not used by the calibration),
# maps built with segmentation, `openplace eval select` with the shipped
# calibration; writes eval-select/alpha_sweep.{csv,png}.
#   sh tools/eval_select.sh [BUILD_DIR] [CALIBRATION]
set -eu
BUILD=${1:-build}
CAL=${2:-data/calibration/lexical.json}
OP="$BUILD/openplace"
WORK=${WORK:-${TMPDIR:-/tmp}/openplace-eval-select}
mkdir -p "$WORK"
maps=""
truth=""
for seed in $(seq 201 215); do
  rooms=$((6 + seed % 13))
  "$OP" synth --quiet --seed "$seed" --rooms-per-floor "$rooms" --points $((rooms * 60000)) --out "$WORK/b$seed"
  "$OP" build --quiet "$WORK/b$seed/scan.ply" --no-snapshots --out "$WORK/m$seed"
  maps="$maps $WORK/m$seed"
  truth="$truth $WORK/b$seed/truth.json"
done
# shellcheck disable=SC2086
"$OP" eval select --maps $maps --truth $truth --instructions data/instructions --calibration "$CAL" --out eval-select
