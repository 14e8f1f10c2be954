#!/usr/bin/env bash
# batch_test.sh — `kire batch LIST -o DIR` run as studios run it: by GNU
# parallel (-j2), rerun, and killed half-way. Three clips, one broken: two
# BVHs equal to `kire convert`'s, one error line; a rerun does no work; a
# run killed with SIGKILL is completed by the rerun without redoing the
# clips it had finished; SIGTERM leaves no temporary behind.
# Usage: batch_test.sh KIRE   (exit 77: GNU parallel missing)
set -u
KIRE=$(realpath "$1")
command -v parallel >/dev/null || { echo "skip: GNU parallel is not installed (scripts/setup.sh --tests)"; exit 77; }
T=$(mktemp -d /tmp/kire-batch-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
ok() { pass=$((pass+1)); }
bad() { echo "FAIL: $*"; failn=$((failn+1)); }
check() { if eval "$2"; then ok; else bad "$1"; fi; }
count() { grep -c "\"status\":\"$1\"" "$2"; }

cd "$T"
"$KIRE" render-demo -o a.mp4 --seconds 1 || bad "render-demo a"
"$KIRE" render-demo -o b.mp4 --seconds 1.5 --camera-angle 35 || bad "render-demo b"
printf 'not a video\n' > broken.mp4
printf '%s\n' "$T/a.mp4" "# a comment" "" "$T/broken.mp4" "$T/b.mp4" > list
mkdir out

# ---- GNU parallel, two jobs, one clip each ----
parallel -j2 --pipe -N1 "$KIRE" batch - -o out -q < list > run1.jsonl
rc=$?
check "parallel exits non-zero for the broken clip (got $rc)" '[ $rc -ne 0 ]'
check "two clips done" '[ "$(count done run1.jsonl)" = 2 ]'
check "one error line" '[ "$(count error run1.jsonl)" = 1 ]'
check "the error names the broken clip and exit 4" 'grep "\"status\":\"error\"" run1.jsonl | grep -q "broken.mp4.*\"exit\":4"'
check "every line is one JSON object" '[ "$(grep -c "^{.*}$" run1.jsonl)" = 3 ]'
check "two BVHs and nothing else" '[ "$(ls -A out | sort | tr "\n" " ")" = "a.bvh b.bvh " ]'
"$KIRE" convert a.mp4 -o a_direct.bvh -q && "$KIRE" convert b.mp4 -o b_direct.bvh -q
check "batch output equals kire convert (a)" 'cmp -s out/a.bvh a_direct.bvh'
check "batch output equals kire convert (b)" 'cmp -s out/b.bvh b_direct.bvh'
cp -p out/a.bvh a.keep

# ---- rerun: no work ----
sleep 1
parallel -j2 --pipe -N1 "$KIRE" batch - -o out -q < list > run2.jsonl
check "rerun converts nothing" '[ "$(count done run2.jsonl)" = 0 ] && [ "$(count skipped run2.jsonl)" = 2 ]'
check "rerun leaves the BVHs untouched" 'cmp -s out/a.bvh a.keep && [ "$(stat -c %Y out/a.bvh)" = "$(stat -c %Y a.keep)" ]'

# ---- killed half-way (SIGKILL: a crash), then rerun ----
for i in 1 2 3 4; do cp b.mp4 "c$i.mp4"; echo "$T/c$i.mp4"; done > list4
mkdir out4
"$KIRE" batch list4 -o out4 -q > killed.jsonl &
pid=$!
for _ in $(seq 1 300); do [ -e out4/c1.bvh ] && break; sleep 0.05; done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
check "the first clip was finished before the kill" '[ -e out4/c1.bvh ]'
n_before=$(ls out4/*.bvh 2>/dev/null | wc -l)
check "the kill came before the end (got $n_before of 4)" '[ "$n_before" -lt 4 ]'
stamp=$(stat -c %Y out4/c1.bvh)
"$KIRE" batch list4 -o out4 -q > resumed.jsonl
check "rerun skips the $n_before finished clips" '[ "$(count skipped resumed.jsonl)" = "$n_before" ]'
check "rerun converts the rest" '[ "$(count done resumed.jsonl)" = "$((4 - n_before))" ]'
check "all four BVHs there, equal to convert's" 'for i in 1 2 3 4; do cmp -s out4/c$i.bvh b_direct.bvh || exit 1; done'
check "the finished clip was not redone" '[ "$(stat -c %Y out4/c1.bvh)" = "$stamp" ]'

# ---- SIGTERM: the clip under way leaves no temporary ----
mkdir out5
"$KIRE" batch list4 -o out5 -q > /dev/null &
pid=$!
for _ in $(seq 1 300); do ls -A out5 | grep -q . && break; sleep 0.02; done
sleep 0.2
kill -TERM $pid; wait $pid; rc=$?
check "SIGTERM exits 130 (got $rc)" '[ $rc = 130 ]'
check "no temporary left after SIGTERM" '! ls -A out5 | grep -q "\.kire-"'

# ---- bad use ----
"$KIRE" batch list -o nowhere -q 2> err.txt; rc=$?
check "a missing output folder is refused with exit 2 (got $rc)" '[ $rc = 2 ] && grep -q "existing folder" err.txt'
"$KIRE" batch missing.txt -o out -q 2> err.txt; rc=$?
check "a missing list is refused with exit 3 (got $rc)" '[ $rc = 3 ] && grep -q "cannot read the list" err.txt'
printf '%s\n' "$T/a.mp4" "$T/sub/a.mp4" > dup; mkdir -p sub; cp a.mp4 sub/; mkdir out6
"$KIRE" batch dup -o out6 -q > dup.jsonl
check "two clips with one output name: the second is an error" '[ "$(count done dup.jsonl)" = 1 ] && grep -q "earlier clip" dup.jsonl'

echo "batch: $pass passed, $failn failed"
[ "$failn" = 0 ]
