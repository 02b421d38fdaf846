#!/bin/sh
# ctest Install.IntoAPrefix: `cmake --install` into a scratch prefix puts the binary, the shipped data
# where the binary looks for it (../share/openplace), the headers and the libraries in place, and the
# installed binary runs.
set -eu
cmake=$1
build=$2
prefix=$(mktemp -d "${TMPDIR:-/tmp}/openplace-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
"$cmake" --install "$build" --prefix "$prefix" > "$prefix.log" 2>&1 || { cat "$prefix.log"; rm -f "$prefix.log"; exit 1; }
rm -f "$prefix.log"
for f in bin/openplace share/openplace/calibration/lexical.json share/openplace/calibration/lexical-shape.json \
         share/openplace/priors/room_shape.json share/openplace/instructions/kitchen.jsonl \
         include/openplace/segment/segment.h include/openplace/util/version.h include/openplace/io/point_cloud.h; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
ls "$prefix"/lib*/libopenplace_segment.a > /dev/null 2>&1 || { echo "not installed: libopenplace_segment.a"; exit 1; }
[ ! -e "$prefix/include/openplace/testing" ] || { echo "test helpers installed"; exit 1; }
"$prefix/bin/openplace" --version > /dev/null 2>&1 || "$prefix/bin/openplace" --help > /dev/null
echo "installed into $prefix: ok"
