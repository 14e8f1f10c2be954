#!/usr/bin/env bash
# studio_test.sh — Kire Studio's server as a browser and a hostile client
# meet it: listens on loopback only; the page and three.js are served, no
# other path (traversal refused); an upload is converted and its download
# equals `kire convert --settings` with the settings file the studio gives;
# a non-video fails with the CLI's message naming the user's file; an
# oversize upload is refused before it is read; a file name with ../ stays
# in the private folder; 200 concurrent requests and a client that goes
# away mid-upload leave it serving; SIGTERM stops it and removes the
# uploads. Run by `make test` and, with the sanitizers, by `make asan`.
# Usage: studio_test.sh KIRE   (exit 77: built without libmicrohttpd)
set -u
KIRE=$(realpath "$1")
"$KIRE" studio --help >/dev/null 2>&1 || true
T=$(mktemp -d /tmp/kire-studio-test-XXXXXX)
trap 'kill $SRV 2>/dev/null; rm -rf "$T"' EXIT
pass=0; failn=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; failn=$((failn+1)); fi; }
command -v curl >/dev/null || { echo "skip: curl is not installed"; exit 77; }
PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export TMPDIR="$T"
"$KIRE" studio --no-browser --port "$PORT" --max-upload 3 > "$T/server.log" 2>&1 &
SRV=$!
for _ in $(seq 1 100); do curl -s "http://127.0.0.1:$PORT/api/info" >/dev/null && break; sleep 0.05; done
if grep -q "built without Kire Studio" "$T/server.log"; then echo "skip: kire built without libmicrohttpd"; exit 77; fi
U="http://127.0.0.1:$PORT"
code() { curl -s -o /dev/null -w '%{http_code}' "$@"; }

# ---- loopback only, the page and nothing else ----
check "listens on 127.0.0.1 only" "grep -qi ':$(printf %04X "$PORT") ' /proc/net/tcp && awk 'NR>1 && \$4==\"0A\" {print \$2}' /proc/net/tcp | grep -i ':$(printf %04X "$PORT")\$' | grep -qx '0100007F:$(printf %04X "$PORT")'"
check "the page" '[ "$(code "$U/")" = 200 ] && curl -s "$U/" | grep -q "Kire Studio"'
check "three.js served locally" '[ "$(code "$U/static/three.module.js")" = 200 ] && [ "$(code "$U/static/BVHLoader.js")" = 200 ]'
check "no CDN in the page" '! curl -s "$U/" "$U/static/studio.js" | grep -Eq "https?://"'
check "a traversal path is refused" '[ "$(code --path-as-is "$U/static/../../../../etc/passwd")" = 404 ] && [ "$(code --path-as-is "$U/../index.html")" = 404 ]'
check "an unknown job is 404" '[ "$(code "$U/api/jobs/99")" = 404 ]'

# ---- a clip: upload, convert, download = kire convert --settings ----
"$KIRE" render-demo -o "$T/demo.mp4" --seconds 2 -q
id=$(curl -s -X POST --data-binary @"$T/demo.mp4" -H 'X-Kire-Name: ..%2F..%2Fdemo%20clip.mp4' "$U/api/jobs?model=full" | sed 's/[^0-9]//g')
check "upload accepted (job $id)" '[ -n "$id" ]'
for _ in $(seq 1 600); do curl -s "$U/api/jobs/$id" | grep -q '"state":"\(ready\|failed\)"' && break; sleep 0.1; done
check "converted" 'curl -s "$U/api/jobs/$id" | grep -q "\"state\":\"ready\""'
check "the ../ name stayed a name" 'curl -s "$U/api/jobs/$id" | grep -q "\"name\":\"demo_clip.mp4\"" && [ ! -e "$T/../demo_clip.mp4" ] && [ ! -e "$T/demo clip.mp4" ]'
check "the upload lives in the private folder, mode 0700" 'd=$(ls -d "$T"/kire-studio-*) && [ "$(stat -c %a "$d")" = 700 ] && [ -e "$d/$id.mp4" ]'
q='strength=2.5&hold=0.2&preset=snappy'
curl -s -o "$T/settings.json" "$U/api/jobs/$id/settings.json?$q"
curl -s -o "$T/studio.bvh" "$U/api/jobs/$id/download.bvh?$q"
"$KIRE" convert "$T/demo.mp4" -o "$T/cli.bvh" --settings "$T/settings.json" -q
check "the studio's BVH equals kire convert --settings" 'cmp -s "$T/studio.bvh" "$T/cli.bvh"'
curl -s -o "$T/s0.bvh" "$U/api/jobs/$id/motion.bvh?strength=0"
check "the strength changes the motion" '! cmp -s "$T/s0.bvh" "$T/studio.bvh"'
curl -s -o "$T/stats.json" "$U/api/jobs/$id/download.stats.json?strength=2"
check "the blocks' numbers download (as --stats)" 'grep -q "\"movements\"" "$T/stats.json"'
check "the blocks' picture download (as --plot)" '[ "$(code "$U/api/jobs/$id/download.blocks.png?strength=2")" = 200 ] && curl -s "$U/api/jobs/$id/download.blocks.png" | head -c 4 | grep -q PNG'
check "VMD download" '[ "$(code "$U/api/jobs/$id/download.vmd?strength=1")" = 200 ]'
curl -s -o "$T/studio.landmarks.json" "$U/api/jobs/$id/download.landmarks.json"
"$KIRE" convert "$T/demo.mp4" -o "$T/x.bvh" --landmarks "$T/conv.landmarks.json" -q
check "the landmark file equals kire convert --landmarks (but its source name)" \
  'diff <(grep -v "\"source\"" "$T/studio.landmarks.json") <(grep -v "\"source\"" "$T/conv.landmarks.json") >/dev/null && grep -q "\"source\": \"demo_clip.mp4\"" "$T/studio.landmarks.json"'
check "a setting the fit owns is refused" '[ "$(code "$U/api/jobs/$id/motion.bvh?model=lite")" = 400 ]'
check "a bad value gets the CLI message" 'curl -s "$U/api/jobs/$id/motion.bvh?strength=9" | grep -q "between 0 and 3"'
check "the video seeks (byte ranges)" '[ "$(code -r 10-19 "$U/api/jobs/$id/video")" = 206 ]'

# ---- a BVH in: emphasis and downloads as kire convert IN.bvh does ----
"$KIRE" render-demo -o "$T/truth.mp4" --truth-bvh "$T/truth.bvh" --seconds 2 -q
bid=$(curl -s -X POST --data-binary @"$T/truth.bvh" -H 'X-Kire-Name: truth.bvh' "$U/api/jobs" | sed 's/[^0-9]//g')
for _ in $(seq 1 100); do curl -s "$U/api/jobs/$bid" | grep -q '"state":"\(ready\|failed\)"' && break; sleep 0.05; done
check "a BVH upload is ready at once, without a video" 'curl -s "$U/api/jobs/$bid" | grep -q "\"state\":\"ready\".*\"video\":0"'
curl -s -o "$T/bs.json" "$U/api/jobs/$bid/settings.json?strength=2"
curl -s -o "$T/b_studio.vmd" "$U/api/jobs/$bid/download.vmd?strength=2"
"$KIRE" convert "$T/truth.bvh" -o "$T/b_cli.vmd" --settings "$T/bs.json" -q
check "its VMD equals kire convert IN.bvh -o OUT.vmd --settings" 'cmp -s "$T/b_studio.vmd" "$T/b_cli.vmd"'

# ---- a VMD in (the standard MMD model): as kire emphasize IN.vmd does ----
"$KIRE" convert "$T/demo.mp4" -o "$T/demo.vmd" -q
vid=$(curl -s -X POST --data-binary @"$T/demo.vmd" -H 'X-Kire-Name: demo.vmd' "$U/api/jobs" | sed 's/[^0-9]//g')
for _ in $(seq 1 100); do curl -s "$U/api/jobs/$vid" | grep -q '"state":"\(ready\|failed\)"' && break; sleep 0.05; done
check "a VMD upload is ready" 'curl -s "$U/api/jobs/$vid" | grep -q "\"state\":\"ready\""'
curl -s -o "$T/vs.json" "$U/api/jobs/$vid/settings.json?strength=2&keys=blocks"
curl -s -o "$T/v_studio.vmd" "$U/api/jobs/$vid/download.vmd?strength=2&keys=blocks"
curl -s -o "$T/v_studio.bvh" "$U/api/jobs/$vid/download.bvh?strength=2&keys=blocks"
"$KIRE" emphasize "$T/demo.vmd" -o "$T/v_cli.vmd" --settings "$T/vs.json" -q
"$KIRE" emphasize "$T/demo.vmd" -o "$T/v_cli.bvh" --settings "$T/vs.json" -q
check "its VMD equals kire emphasize IN.vmd -o OUT.vmd --settings" 'cmp -s "$T/v_studio.vmd" "$T/v_cli.vmd"'
check "its BVH equals kire emphasize IN.vmd -o OUT.bvh --settings" 'cmp -s "$T/v_studio.bvh" "$T/v_cli.bvh"'
check "and it has blocks for the timeline" 'curl -s "$U/api/jobs/$vid/blocks.json?strength=2" | grep -q "\"found\":1"'

# ---- bad uploads ----
printf 'this is not a video\n' > "$T/notes.mp4"
bad=$(curl -s -X POST --data-binary @"$T/notes.mp4" -H 'X-Kire-Name: notes.mp4' "$U/api/jobs" | sed 's/[^0-9]//g')
for _ in $(seq 1 100); do curl -s "$U/api/jobs/$bad" | grep -q '"state":"failed"' && break; sleep 0.05; done
check "a non-video fails with the CLI's message, naming the user's file" \
  'curl -s "$U/api/jobs/$bad" | grep -q "\"error\":\"notes.mp4 is not a video or image Kire can read" && ! curl -s "$U/api/jobs/$bad" | grep -q kire-studio-'
head -c 4000000 /dev/urandom > "$T/big.mp4"
check "an oversize upload is refused (413)" '[ "$(code -X POST --data-binary @"$T/big.mp4" "$U/api/jobs")" = 413 ]'
check "an empty upload is refused" '[ "$(code -X POST --data-binary @/dev/null "$U/api/jobs")" = 400 ]'

# ---- load and a client that goes away ----
seq 1 200 | xargs -P 50 -I{} curl -s -o /dev/null -w '%{http_code}\n' "$U/api/jobs/$id" > "$T/load.txt"
check "200 concurrent requests all answered ($(sort "$T/load.txt" | uniq -c | tr '\n' ' '))" '[ "$(grep -c "^200$" "$T/load.txt")" = 200 ]'
head -c 2500000 /dev/urandom > "$T/slow.mp4"
files_before=$(ls "$T"/kire-studio-*/ | grep -c .)
curl -s -o /dev/null --limit-rate 200k --max-time 1 -X POST --data-binary @"$T/slow.mp4" "$U/api/jobs" 2>/dev/null
sleep 0.5
check "still serving after a client left mid-upload" '[ "$(code "$U/api/info")" = 200 ]'
check "its partial upload was removed" '[ "$(ls "$T"/kire-studio-*/ | grep -c .)" = "$files_before" ]'

# ---- stop ----
kill -TERM $SRV; wait $SRV; rc=$?
check "SIGTERM stops it cleanly (exit $rc)" '[ $rc = 0 ]'
check "the uploads were removed" '! ls -d "$T"/kire-studio-* 2>/dev/null | grep -q .'
check "no error or leak report" '! grep -Eq "ERROR|LeakSanitizer|runtime error" "$T/server.log"'
echo "studio: $pass passed, $failn failed"
[ "$failn" = 0 ]
