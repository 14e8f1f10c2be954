#!/usr/bin/env bash
# bench_convert.sh — whole `kire convert` against `kire landmarks` alone on
# the same clips: frames per second, their ratio, and peak memory (RSS).
# A benchmark: it prints figures and never fails on them.
set -euo pipefail
BUILD="${1:-build}"
cd "$(dirname "$0")/.."
KIRE="$BUILD/kire"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$KIRE" render-demo -o "$T/demo.mp4" --force
clips=("$T/demo.mp4")
for c in ../shared/data/videos/openpose_video.avi ../shared/data/videos/sports2d_demo.mp4; do
  [[ -f "$c" ]] && clips+=("$c")
done
frames() { ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$1"; }
run() { # prints "seconds peak_kib"
  /usr/bin/time -f "%e %M" -o "$T/time" "$@" >/dev/null 2>&1
  cat "$T/time"
}
echo "| clip | frames | landmarks fps | convert fps | ratio | landmarks peak MiB | convert peak MiB |"
echo "|---|---|---|---|---|---|---|"
for c in "${clips[@]}"; do
  n=$(frames "$c")
  read -r tl ml < <(run "$KIRE" landmarks "$c" -o "$T/l.json" --force -q)
  read -r tc mc < <(run "$KIRE" convert "$c" -o "$T/c.bvh" --force -q)
  awk -v name="$(basename "$c")" -v n="$n" -v tl="$tl" -v tc="$tc" -v ml="$ml" -v mc="$mc" 'BEGIN {
    printf "| %s | %d | %.1f | %.1f | %.2f | %.0f | %.0f |\n", name, n, n/tl, n/tc, tl/tc, ml/1024, mc/1024 }'
done

# Threads: the default (at most the CPUs this process may run on, the pool
# or the caller's thread alone, whichever has been faster) against one
# thread, on an idle machine and next to one busy process per CPU but one.
echo
echo "| machine | landmarks s, default threads | landmarks s, --threads 1 | default / 1 |"
echo "|---|---|---|---|"
busy_pids=()
for state in idle busy; do
  if [[ $state == busy ]]; then
    for ((c = 1; c < $(nproc); c++)); do (while :; do :; done) & busy_pids+=($!); done
    sleep 0.5
  fi
  td=0; t1=0
  for r in 1 2 3; do # alternated, best of three
    a=$(run "$KIRE" landmarks "$T/demo.mp4" -o "$T/l.json" --force -q | cut -d' ' -f1)
    b=$(run "$KIRE" landmarks "$T/demo.mp4" -o "$T/l.json" --force -q --threads 1 | cut -d' ' -f1)
    td=$(awk -v a="$a" -v t="$td" 'BEGIN { print (t == 0 || a < t) ? a : t }')
    t1=$(awk -v b="$b" -v t="$t1" 'BEGIN { print (t == 0 || b < t) ? b : t }')
  done
  awk -v s="$state" -v a="$td" -v b="$t1" 'BEGIN { printf "| %s | %.2f | %.2f | %.2f |\n", s, a, b, a/b }'
done
kill "${busy_pids[@]}" 2>/dev/null || true
