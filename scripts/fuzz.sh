#!/usr/bin/env bash
# fuzz.sh — runs each fuzz target (BVH reader, TFLite model reader, JSON
# reader, VMD and PMX readers) under libFuzzer with AddressSanitizer + UBSan
# and a 512 MB memory cap (-rss_limit_mb) for a bounded time,
# and prints executions per target. Any crashing input is saved in
# tests/fuzz-regressions/<target>/ (replayed by the test suite from then on).
# usage: scripts/fuzz.sh [SECONDS_PER_TARGET]   (default 60)
set -euo pipefail
cd "$(dirname "$0")/.."
SECS="${1:-60}"
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || {
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev >/dev/null; }
done
scripts/setup.sh
B=build-fuzz
mkdir -p "$B"
CF="-O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -Iinclude -Isrc -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE"
clang $CF fuzz/fuzz_bvh.c src/core/error.c src/io/bvh.c src/io/file.c src/io/atomic.c src/motion/*.c -lm -o "$B/fuzz_bvh"
clang $CF fuzz/fuzz_tflite.c src/core/error.c src/nn/*.c -lm -o "$B/fuzz_tflite"
clang $CF fuzz/fuzz_json.c src/core/error.c src/io/json.c src/io/file.c src/io/atomic.c -lm -o "$B/fuzz_json"
clang $CF fuzz/fuzz_vmd.c src/core/error.c src/io/vmd.c src/io/pmx.c src/io/sjis.c src/io/file.c src/io/atomic.c src/mmd/standard.c src/mmd/pose.c src/motion/*.c -lm -o "$B/fuzz_vmd"
clang $CF fuzz/fuzz_pmx.c src/core/error.c src/io/pmx.c src/io/vmd.c src/io/sjis.c src/io/file.c src/io/atomic.c src/mmd/standard.c src/mmd/pose.c src/motion/*.c -lm -o "$B/fuzz_pmx"
echo "| target | seconds | executions | executions/s | crashes saved |"
echo "|---|---|---|---|---|"
for t in bvh tflite json vmd pmx; do
  work=$(mktemp -d)
  cp fuzz/corpus/$t/* "$work/" 2>/dev/null || true
  [[ $t == tflite ]] && cp models/pose_detection.tflite "$work/" 
  mkdir -p tests/fuzz-regressions/$t
  before=$(ls tests/fuzz-regressions/$t | wc -l)
  log="$B/$t.log"
  "$B/fuzz_$t" -max_total_time="$SECS" -print_final_stats=1 -rss_limit_mb=512 -timeout=10 \
    -max_len=$([[ $t == tflite ]] && echo 3000000 || echo 65536) \
    -artifact_prefix=tests/fuzz-regressions/$t/ "$work" >"$log" 2>&1 || true
  execs=$(grep -m1 'stat::number_of_executed_units' "$log" | awk '{print $2}')
  after=$(ls tests/fuzz-regressions/$t | wc -l)
  awk -v t="$t" -v s="$SECS" -v e="${execs:-0}" -v c="$((after - before))" 'BEGIN { printf "| %s | %d | %d | %.0f | %d |\n", t, s, e, e / s, c }'
  rm -rf "$work"
done
