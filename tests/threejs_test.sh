#!/usr/bin/env bash
# threejs_test.sh — Kire's BVH in three.js's own BVHLoader (npm `three`), in
# headless Chromium (Debian's, driven by npm `playwright-core`): every bone
# where Kire's forward kinematics puts it (within 1 mm, at three frames),
# and a screenshot of the skeleton (threejs_skeleton.png beside the test
# binaries). Skipped (77) where Chromium or the npm packages are absent
# (`scripts/setup.sh --tests` installs them).
set -u
KIRE="$1"
FK="$(dirname "$KIRE")/tests/fk_dump"
here=$(cd "$(dirname "$0")" && pwd)
[[ -x /usr/bin/chromium && -d "$here/threejs/node_modules/three" && -d "$here/threejs/node_modules/playwright-core" ]] ||
  { echo "chromium or tests/threejs/node_modules missing: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-threejs-XXXXXX)
trap 'rm -rf "$T"' EXIT
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 --force && "$KIRE" convert "$T/d.mp4" -o "$T/d.bvh" -q || exit 1
shot="$(dirname "$KIRE")/tests/threejs_skeleton.png"
timeout 120 node "$here/threejs/run.mjs" "$T/d.bvh" "$shot" 0 20 45 > "$T/three.txt" || { echo "FAIL: three.js page"; exit 1; }
"$FK" "$T/d.bvh" 0 20 45 > "$T/kire.txt"
n=$(wc -l < "$T/kire.txt")
res=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/kire.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/three.txt" | sort) |
      awk '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2); if (d>w) w=d; n++} END {printf "%d %.6f", n, w}')
echo "three.js joints compared: ${res%% *} of $n, largest distance ${res##* } m; screenshot $shot"
[[ ${res%% *} == "$n" && -s "$shot" ]] && awk -v w="${res##* }" 'BEGIN { exit !(w < 0.001) }' || { echo "FAIL: three.js bones differ from Kire's FK"; exit 1; }
echo "1 passed, 0 failed"
