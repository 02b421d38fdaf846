#!/bin/sh
# Synthetic one-floor buildings and their maps, for calibration and held-out
# evaluation: seeds FIRST..LAST, 6-18 rooms (6 + seed mod 13), scanner
# sampling at 60 k points per room, maps built with segmentation and default
# options plus BUILD_ARGS (e.g. --ignore-labels) into WORK/m<seed><SUFFIX>.
# Scans are reused when present. Prints two lines: "maps: DIR..." and
# "truth: FILE...".
#   [BUILD_ARGS=...] [SUFFIX=...] sh tools/synthetic_maps.sh BUILD_DIR FIRST LAST WORK_DIR
set -eu
OP="$1/openplace"
WORK="$4"
mkdir -p "$WORK"
maps=""
truth=""
for seed in $(seq "$2" "$3"); do
  rooms=$((6 + seed % 13))
  if [ ! -f "$WORK/b$seed/truth.json" ]; then
    "$OP" synth --quiet --seed "$seed" --rooms-per-floor "$rooms" --points $((rooms * 60000)) --out "$WORK/b$seed"
  fi
  # shellcheck disable=SC2086
  "$OP" build --quiet "$WORK/b$seed/scan.ply" --no-snapshots ${BUILD_ARGS:-} --out "$WORK/m$seed${SUFFIX:-}" 2>/dev/null
  maps="$maps $WORK/m$seed${SUFFIX:-}"
  truth="$truth $WORK/b$seed/truth.json"
done
echo "maps:$maps"
echo "truth:$truth"
