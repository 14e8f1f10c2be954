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
