#!/usr/bin/env bash
# silhouette_cli_test.sh — the seed's silhouette estimator as a user runs it
# (issue 16): `--estimator silhouette` on convert, landmarks and blocks, from
# BlazePose's mask and from the clip's background, with and without seed
# points; bad seeds get one line and nothing written; the shared real clips
# (when present) run through to a BVH that reads back, and the summary says
# in how many frames each point was seen.
set -u
KIRE="$1"
SHARED="${KIRE_SHARED_DATA:-${2:-}}"
T=$(mktemp -d /tmp/kire-sil-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
ok() { pass=$((pass+1)); }
bad() { echo "FAIL: $*"; failn=$((failn+1)); }
bvh_reads() { "$KIRE" resample "$1" -o "$T/rs.bvh" --fps 24 --force -q && grep -q "^MOTION" "$T/rs.bvh"; }

"$KIRE" render-demo -o "$T/demo.mp4" -q || { echo "FAIL: render-demo"; exit 1; }
# convert: a BVH, the landmark file says where its points came from, the summary counts the points.
"$KIRE" convert "$T/demo.mp4" -o "$T/s.bvh" --estimator silhouette --landmarks "$T/s.json" --overlay "$T/s.mp4" 2> "$T/log" && ok || bad "convert: $(cat "$T/log")"
bvh_reads "$T/s.bvh" && ok || bad "the silhouette BVH does not read back"
grep -q '"model": "silhouette"' "$T/s.json" && ok || bad "landmarks do not name the silhouette estimator"
line=$(grep "kire: silhouette (BlazePose's mask): seen in head" "$T/log")
[[ -n "$line" ]] && ok || bad "no summary of the points seen: $(cat "$T/log")"
# Kire's figure: every point seen in most of the 120 frames.
for p in head left_hand right_hand left_foot right_foot; do
  n=$(sed -n "s/.* $p \([0-9]*\).*/\1/p" <<< "$line")
  [[ -n "$n" && "$n" -ge 100 ]] && ok || bad "$p seen in only ${n:-?} frames: $line"
done
[[ -s "$T/s.mp4" ]] && ok || bad "no overlay"
# The overlay draws the features: the contour's yellow is on the frame, far more than on BlazePose's overlay.
"$KIRE" convert "$T/demo.mp4" -o "$T/b.bvh" --overlay "$T/b.mp4" -q || bad "blazepose convert"
yellow() {
  ffmpeg -v error -y -ss 2 -i "$1" -frames:v 1 -f rawvideo -pix_fmt rgb24 "$T/f.rgb" </dev/null
  python3 -c "
import sys
d = open('$T/f.rgb', 'rb').read()
print(sum(1 for i in range(0, len(d), 3) if d[i] > 200 and d[i+1] > 180 and d[i+2] < 120))"
}
ys=$(yellow "$T/s.mp4"); yb=$(yellow "$T/b.mp4")
[[ $ys -gt 300 && $ys -gt $((3 * yb)) ]] && ok || bad "overlay has no contour drawn ($ys yellow pixels, $yb on BlazePose's)"
# The same clip through BlazePose gives a different motion: the estimator is really switched.
! cmp -s "$T/s.bvh" "$T/b.bvh" && ok || bad "silhouette and blazepose BVH are the same"
# landmarks and blocks take the option too.
"$KIRE" landmarks "$T/demo.mp4" -o "$T/l.json" --estimator silhouette -q && grep -q '"model": "silhouette"' "$T/l.json" && ok || bad "landmarks --estimator"
"$KIRE" blocks "$T/demo.mp4" --plot "$T/p.png" --stats "$T/p.json" --estimator silhouette -q && [[ -s "$T/p.png" && -s "$T/p.json" ]] && ok || bad "blocks --estimator"
# Background subtraction: no model needed (a folder without models is fine).
"$KIRE" landmarks "$T/demo.mp4" -o "$T/bg.json" --estimator silhouette --silhouette background --models "$T/nomodels" -q && ok || bad "background silhouette needs no model"
# Seeds: the five points of frame 0 from Kire's own truth.
"$KIRE" render-demo -o "$T/demo2.mp4" --truth "$T/truth.json" -q
python3 - "$T/truth.json" "$T/seeds.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1])); n = t['joint_names']; px = t['frames'][0]['pixels']
names = {'head': 'HeadTop', 'left_hand': 'LeftHandTip', 'right_hand': 'RightHandTip', 'left_foot': 'LeftToeTip', 'right_foot': 'RightToeTip'}
json.dump({k: px[n.index(v)][:2] for k, v in names.items()}, open(sys.argv[2], 'w'))
PY
"$KIRE" convert "$T/demo2.mp4" -o "$T/seeded.bvh" --estimator silhouette --seed-points "$T/seeds.json" -q && bvh_reads "$T/seeded.bvh" && ok || bad "seeded convert"
# Bad seeds: one line, exit code, nothing written.
expect_fail() { # name rc out args...
  local name=$1 rc=$2 out=$3; shift 3
  local msg; msg=$("$KIRE" "$@" 2>&1 >/dev/null); local got=$?
  [[ $got == "$rc" ]] && ok || bad "$name: exit $got, expected $rc"
  [[ $(printf '%s\n' "$msg" | wc -l) -eq 1 && "$msg" == kire:* ]] && ok || bad "$name: not one 'kire:' line: $msg"
  [[ ! -e "$out" ]] && ok || bad "$name left $out"
}
echo '{"head": [1, 2]}' > "$T/few.json"
expect_fail "seeds missing points" 4 "$T/x.bvh" convert "$T/demo.mp4" -o "$T/x.bvh" --estimator silhouette --seed-points "$T/few.json"
echo '{"head": [1, 2], "left_hand": [3, 4], "right_hand": [5, 6], "left_foot": [7, 8], "right_foot": [9000, 10]}' > "$T/far.json"
expect_fail "seed outside the frame" 2 "$T/x.bvh" convert "$T/demo.mp4" -o "$T/x.bvh" --estimator silhouette --seed-points "$T/far.json"
expect_fail "seeds file missing" 3 "$T/x.bvh" convert "$T/demo.mp4" -o "$T/x.bvh" --estimator silhouette --seed-points "$T/none.json"
ffmpeg -v error -y -i "$T/demo.mp4" -frames:v 1 "$T/still.png" </dev/null
expect_fail "background of a still image" 2 "$T/x.bvh" convert "$T/still.png" -o "$T/x.bvh" --estimator silhouette --silhouette background
expect_fail "unknown estimator" 2 "$T/x.bvh" convert "$T/demo.mp4" -o "$T/x.bvh" --estimator openpose
expect_fail "body height out of range" 2 "$T/x.bvh" convert "$T/demo.mp4" -o "$T/x.bvh" --estimator silhouette --body-height 7

# The shared real clips: each runs through, the BVH reads back, every point is counted.
if [[ -n "$SHARED" && -d "$SHARED/videos" ]]; then
  for v in "$SHARED"/videos/*.mp4 "$SHARED"/videos/*.avi; do
    [[ -f "$v" ]] || continue
    b=$(basename "$v")
    "$KIRE" convert "$v" -o "$T/$b.bvh" --estimator silhouette 2> "$T/log" && bvh_reads "$T/$b.bvh" && ok || bad "$b: $(tail -1 "$T/log")"
    grep -q "seen in head [0-9]*, left_hand [0-9]*, right_hand [0-9]*, left_foot [0-9]*, right_foot [0-9]* of" "$T/log" && ok || bad "$b: no points summary"
    grep "silhouette" "$T/log"
  done
else
  echo "skip: the shared real clips are absent"
fi
echo "silhouette_cli: $pass passed, $failn failed"
[[ $failn -eq 0 ]]
