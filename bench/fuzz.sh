#!/bin/sh
# Builds the fuzz targets with clang's libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer, then runs each for SECONDS (default 600) on a
# copy of its seed corpus (fuzz/corpus/<target>), with the dictionaries of
# fuzz/dict/ for the text formats. Prints a table: target, seconds,
# executions, coverage (edges), corpus size, findings. Crashes, leaks,
# timeouts and out-of-memory inputs are kept in $OUT/<target>/ (crash-*,
# leak-*, timeout-*, oom-*); replay one with `build-fuzz/fuzz/fuzz_<target> FILE`.
#
#   sh bench/fuzz.sh [SECONDS] [TARGET ...]
#
# Environment: BUILD (default build-fuzz), OUT (default $BUILD/fuzz-runs),
# JOBS (targets run at once, default 1), RSS_MB (default 2048).
set -eu
cd "$(dirname "$0")/.."
SECONDS_EACH=${1:-600}
[ $# -gt 0 ] && shift
BUILD=${BUILD:-build-fuzz}
OUT=${OUT:-$BUILD/fuzz-runs}
JOBS=${JOBS:-1}
RSS_MB=${RSS_MB:-2048}
TARGETS=${*:-$(sed -n '/^set(OPENPLACE_FUZZ_TARGETS/,/)/p' fuzz/CMakeLists.txt | tr -d '()' | sed 's/set//;s/OPENPLACE_FUZZ_TARGETS//' | tr '\n' ' ')}

command -v clang++ >/dev/null || { echo "bench/fuzz.sh: needs clang++ (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOPENPLACE_LIBFUZZER=ON \
  -DOPENPLACE_SANITIZE=address,undefined -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" \
  -DOPENPLACE_BUILD_TESTS=OFF -DOPENPLACE_BUILD_BENCH=OFF >/dev/null
set --
for t in $TARGETS; do set -- "$@" "fuzz_$t"; done
cmake --build "$BUILD" -j"$(nproc)" --target "$@" >/dev/null

mkdir -p "$OUT"
EXE_DIR=$(cd "$BUILD/fuzz" && pwd)
DICT_DIR=$(pwd)/fuzz/dict
run_one() {
  t=$1
  dir="$OUT/$t"
  mkdir -p "$dir/corpus"
  cp -r fuzz/corpus/"$t"/. "$dir/corpus/" 2>/dev/null || true
  dict=""
  [ -f "$DICT_DIR/$t.dict" ] && dict="-dict=$DICT_DIR/$t.dict"
  # -timeout: one input that takes more than 10 s is a hang; -rss_limit_mb and
  # -malloc_limit_mb: a header that makes a reader allocate past 2 GB is a finding.
  (cd "$dir" && "$EXE_DIR/fuzz_$t" corpus $dict -max_total_time="$SECONDS_EACH" -timeout=10 \
     -rss_limit_mb="$RSS_MB" -malloc_limit_mb="$RSS_MB" -max_len=65536 -print_final_stats=1 \
     -artifact_prefix=./ > log.txt 2>&1) || true
}
running=0
for t in $TARGETS; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait; running=0; fi
done
wait

printf '%-18s %8s %12s %8s %8s %s\n' target seconds executions edges corpus findings
for t in $TARGETS; do
  log="$OUT/$t/log.txt"
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  edges=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  corpus=$(ls "$OUT/$t/corpus" | wc -l)
  findings=$(ls "$OUT/$t" | grep -cE '^(crash|leak|timeout|oom|slow-unit)-' || true)
  printf '%-18s %8s %12s %8s %8s %s\n' "$t" "$SECONDS_EACH" "${execs:-?}" "${edges:-?}" "$corpus" "$findings"
done
