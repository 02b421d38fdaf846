#!/bin/sh
# Held-out evaluation of the Select stage (see tools/eval_select.py).
#   sh tools/eval_select.sh [BUILD_DIR]
set -eu
exec python3 "$(dirname "$0")/eval_select.py" --build "${1:-build}"
