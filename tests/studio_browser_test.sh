#!/usr/bin/env bash
# studio_browser_test.sh — Kire Studio end to end in headless Chromium
# (tests/threejs/studio_run.mjs): upload the demo clip, wait for the
# conversion, move the strength slider, check that the character's hand at
# fixed times moves, download the BVH and check that it parses and equals
# `kire convert` with the settings file the page gives, switch to Japanese,
# see a non-video's CLI message on the page. Screenshots: studio.png and
# studio_ja.png beside the test binaries. Reports the slider-to-view
# latency (not asserted). Skipped (77) without Chromium, the npm packages
# or libmicrohttpd.
set -u
KIRE=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
[[ -x /usr/bin/chromium && -d "$here/threejs/node_modules/playwright-core" ]] || { echo "chromium or playwright-core missing: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-studio-e2e-XXXXXX)
trap 'kill $SRV 2>/dev/null; rm -rf "$T"' EXIT
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
TMPDIR="$T" "$KIRE" studio --no-browser --port "$PORT" -q > "$T/server.log" 2>&1 &
SRV=$!
for _ in $(seq 1 100); do curl -s "http://127.0.0.1:$PORT/api/info" >/dev/null && break; sleep 0.05; done
grep -q "built without Kire Studio" "$T/server.log" && { echo "kire built without libmicrohttpd: skipped"; exit 77; }
"$KIRE" render-demo -o "$T/demo.mp4" --seconds 4 -q || exit 1
shot="$(dirname "$KIRE")/tests/studio"
XBOT="$here/../../shared/data/characters/Xbot.glb"
[[ -f "$XBOT" ]] || XBOT=""
out=$(cd "$here/threejs" && timeout 300 node studio_run.mjs "http://127.0.0.1:$PORT/" "$T/demo.mp4" "$T" "$shot" $XBOT) || { echo "FAIL: the page"; echo "$out"; exit 1; }
echo "$out"
pass=0; failn=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; failn=$((failn+1)); fi; }
get() { python3 -c "import json,sys; v=json.loads(sys.argv[1])[sys.argv[2]]; print(v if not isinstance(v, list) else ' '.join(map(str, v)))" "$out" "$1"; }
check "no script error on the page ($(get page_errors))" '[ -z "$(get page_errors)" ]'
check "the hand moved with the strength ($(get hand_moved_m) m)" 'python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 0.02 else 1)" "$(get hand_moved_m)"'
"$KIRE" convert "$T/demo.mp4" -o "$T/cli.bvh" --settings "$T/settings.json" -q
check "the downloaded BVH parses" '"$KIRE" resample "$T/studio.bvh" -o "$T/re.bvh" --fps 30'
check "and equals kire convert --settings (its settings: $(tr -d '\n ' < "$T/settings.json"))" 'cmp -s "$T/studio.bvh" "$T/cli.bvh"'
check "Japanese UI ($(get ja_strength_label))" '[ "$(get ja_strength_label)" = "強さ" ]'
check "a non-video's CLI message on the page" 'get error_shown | grep -q "notes.mp4 is not a video or image Kire can read"'
if [[ -n "$XBOT" ]]; then
  check "the shared Xbot's limbs point as Kire's within 10° ($(get character_angle_deg)°, drawn by $(get character_drawn))" \
    'python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < 10 else 1)" "$(get character_angle_deg)"'
else
  echo "Xbot.glb not in ../shared/data/characters: the character check is skipped"
fi
check "screenshots saved" '[ -s "$shot.png" ] && [ -s "${shot}_ja.png" ]'
echo "slider to updated view: $(get latencies_ms) ms (demo clip, 4 s; reported, not asserted)"
echo "studio page: $pass passed, $failn failed"
[ "$failn" = 0 ]
