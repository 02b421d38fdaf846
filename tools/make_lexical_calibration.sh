#!/bin/sh
# Regenerates data/calibration/lexical.json and lexical-shape.json (see tools/make_lexical_calibration.py).
#   sh tools/make_lexical_calibration.sh [BUILD_DIR]
set -eu
exec python3 "$(dirname "$0")/make_lexical_calibration.py" --build "${1:-build}"
