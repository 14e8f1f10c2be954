#!/usr/bin/env bash
# memory_long.sh — peak memory of `kire convert` (and `kire landmarks`) on a
# 4 s clip and on a 10-minute loop of it: memory must not grow with length
# (target: ratio below 1.5). The clip is ../shared/data/videos/synthetic_pose_1.mp4
# when present, else Kire's own demo clip. A benchmark: prints figures.
set -euo pipefail
BUILD="${1:-build}"
MINUTES="${2:-10}"
cd "$(dirname "$0")/.."
KIRE="$BUILD/kire"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
clip=../shared/data/videos/synthetic_pose_1.mp4
if [[ ! -f "$clip" ]]; then
  "$KIRE" render-demo -o "$T/demo.mp4" --seconds 4 --force
  clip="$T/demo.mp4"
fi
dur=$(ffprobe -v error -show_entries format=duration -of csv=p=0 "$clip")
loops=$(awk -v d="$dur" -v m="$MINUTES" 'BEGIN { printf "%d", m * 60 / d - 1 }')
ffmpeg -v error -y -stream_loop "$loops" -i "$clip" -c copy "$T/long.mp4" </dev/null
long_dur=$(ffprobe -v error -show_entries format=duration -of csv=p=0 "$T/long.mp4")
peak() { /usr/bin/time -f "%e %M" -o "$T/t" "$@" >/dev/null 2>&1; cat "$T/t"; }
echo "| command | clip | seconds of video | wall s | peak MiB |"
echo "|---|---|---|---|---|"
for cmd in convert landmarks; do
  out=$T/out.bvh; [[ $cmd == landmarks ]] && out=$T/out.json
  read -r ts ms < <(peak "$KIRE" $cmd "$clip" -o "$out" --force -q)
  read -r tl ml < <(peak "$KIRE" $cmd "$T/long.mp4" -o "$out" --force -q)
  printf "| %s | %s | %.0f | %.1f | %.0f |\n" "$cmd" "$(basename "$clip")" "$dur" "$ts" "$(awk -v m="$ms" 'BEGIN{print m/1024}')"
  printf "| %s | %s x%d | %.0f | %.1f | %.0f |\n" "$cmd" "$(basename "$clip")" "$((loops + 1))" "$long_dur" "$tl" "$(awk -v m="$ml" 'BEGIN{print m/1024}')"
  awk -v a="$ms" -v b="$ml" -v c="$cmd" -v m="$MINUTES" 'BEGIN { printf "%s: peak memory ratio (%s min loop / one clip) = %.2f (target < 1.5)\n", c, m, b / a }' >&2
done
