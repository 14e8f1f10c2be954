#!/usr/bin/env bash
# reliability_test.sh — the general rules behind issue 11, table-driven over
# every command: every numeric option refuses NaN, infinities, huge and text
# values; every pair of outputs on one path and every output on the input is
# refused; every command stops within a second of SIGINT/SIGTERM with exit
# 130 and leaves nothing; only regular files are replaced, atomically (two
# runs on one new path: exactly one wins); names Kire does not write are
# refused up front; the BVH reader's rules (BOM, ranges, frame time, pipes,
# names); `kire COMMAND --help`; the video options on every video command.
set -u
KIRE=$(realpath "$1")
T=$(mktemp -d /tmp/kire-reliab-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
ok() { pass=$((pass+1)); }
bad() { echo "FAIL: $*"; failn=$((failn+1)); }
no_temp() { ! ls -a "$1" | grep -q '\.kire-'; }
# Files in a folder, except the ones named.
files_except() { local d="$1"; shift; ( cd "$d" && ls -A | grep -vxF -f <(printf '%s\n' "$@") ); }

"$KIRE" render-demo -o "$T/demo.mp4" --seconds 2 --force || bad "render-demo"
"$KIRE" convert "$T/demo.mp4" -o "$T/demo.bvh" -q || bad "convert demo"

# ---- every numeric option: NaN, inf, -inf, 1e308, -1 (where negative is wrong), text ----
numeric=(
  "convert --fov" "convert --fps" "convert --reproj-weight" "convert --mmd-scale" "convert --start" "convert --end"
  "convert --timestep" "convert --threads" "convert --strength" "convert --hold" "convert --cartoon" "convert --step"
  "convert --spacing" "convert --still" "convert --ceiling" "convert --max-hand-speed" "convert --max-foot-speed"
  "convert --smooth" "landmarks --start" "landmarks --threads" "landmarks --timestep"
  "emphasize --strength" "emphasize --emphasis" "emphasize --hold" "emphasize --cartoon" "emphasize --step"
  "emphasize --spacing" "emphasize --still" "emphasize --ceiling" "emphasize --max-hand-speed" "emphasize --max-foot-speed"
  "blocks --strength" "blocks --still" "blocks --start" "blocks --end" "blocks --threads"
  "resample --fps" "render-demo --seconds" "render-demo --camera-angle" "render-demo --motion-start" "render-demo --size"
)
for entry in "${numeric[@]}"; do
  read -r cmd opt <<< "$entry"
  case $cmd in
    convert) args=("$T/demo.mp4" -o "$T/n.bvh") ;;
    landmarks) args=("$T/demo.mp4" -o "$T/n.json") ;;
    emphasize|resample) args=("$T/demo.bvh" -o "$T/n.bvh") ;;
    blocks) args=("$T/demo.bvh" --stats "$T/n.json") ;;
    render-demo) args=(-o "$T/n.mp4") ;;
  esac
  values=(nan NaN inf -inf 1e308 -1e308 abc "" 3x)
  [[ $opt != --camera-angle ]] && values+=(-1)
  for v in "${values[@]}"; do
    msg=$("$KIRE" "$cmd" "${args[@]}" "$opt" "$v" -q 2>&1); rc=$?
    [[ $rc == 2 && $(printf '%s\n' "$msg" | wc -l) == 1 && -z $(files_except "$T" demo.mp4 demo.bvh) ]] && ok ||
      { bad "$cmd $opt '$v': exit $rc, '$msg'"; rm -f "$T"/n.*; }
  done
done

# ---- every pair of outputs on one path, and every output on the input ----
pairs=(
  "convert demo.mp4 -o --landmarks" "convert demo.mp4 -o --overlay" "convert demo.mp4 --landmarks --overlay"
  "emphasize demo.bvh -o --stats" "emphasize demo.bvh -o --plot" "emphasize demo.bvh --stats --plot"
  "blocks demo.bvh --stats --plot" "render-demo - -o --truth" "render-demo - -o --truth-bvh" "render-demo - --truth --truth-bvh"
)
for entry in "${pairs[@]}"; do
  read -r cmd in a b <<< "$entry"
  inarg=(); [[ $in != - ]] && inarg=("$T/$in")
  for path in "$T/same.out" "$T/same.bvh"; do
    need=(); [[ $cmd == emphasize && $a != -o && $b != -o ]] && need=(-o "$T/x.bvh")
    [[ $cmd == convert && $a != -o && $b != -o ]] && need=(-o "$T/x.bvh")
    [[ $cmd == render-demo && $a != -o && $b != -o ]] && need=(-o "$T/x.mp4")
    msg=$("$KIRE" "$cmd" "${inarg[@]}" "${need[@]}" "$a" "$path" "$b" "$path" --force -q 2>&1); rc=$?
    [[ $rc == 2 && $msg == *"same file"* && -z $(files_except "$T" demo.mp4 demo.bvh) ]] && ok ||
      { bad "$cmd $a = $b: exit $rc, '$msg'"; rm -f "$T"/same.* "$T"/x.*; }
  done
done
cp "$T/demo.bvh" "$T/keep.bvh"
for entry in "convert -o" "emphasize -o" "emphasize --stats" "emphasize --plot" "blocks --stats" "blocks --plot" "resample -o"; do
  read -r cmd opt <<< "$entry"
  extra=(); [[ $cmd == resample ]] && extra=(--fps 60)
  [[ $cmd == emphasize && $opt != -o ]] && extra=(-o "$T/x.bvh")
  msg=$("$KIRE" "$cmd" "$T/keep.bvh" "$opt" "$T/keep.bvh" "${extra[@]}" --force -q 2>&1); rc=$?
  [[ $rc == 2 && $msg == *"is the input"* ]] && cmp -s "$T/keep.bvh" "$T/demo.bvh" && [[ ! -e "$T/x.bvh" ]] && ok ||
    bad "$cmd $opt onto its input: exit $rc, '$msg'"
done
"$KIRE" convert "$T/demo.mp4" -o "$T/o.bvh" --overlay "$T/demo.mp4" --force -q 2>/dev/null; rc=$?
[[ $rc == 2 && -s "$T/demo.mp4" && ! -e "$T/o.bvh" ]] && ok || bad "convert --overlay onto its input: exit $rc"
rm -f "$T/keep.bvh"

# ---- names whose extension Kire does not write: refused before any work ----
for entry in "convert -o x.txt" "convert -o x.bvh --overlay x.png" "convert -o x.bvh --landmarks x.txt" "landmarks -o x.bvh" \
             "emphasize -o x.json" "blocks --plot x.jpg" "blocks --stats x.bvh" "resample -o x.vmd --fps 60" \
             "render-demo -o x.bvh" "render-demo -o x.mp4 --truth x.txt"; do
  read -r cmd rest <<< "$entry"
  in=(); case $cmd in convert|landmarks) in=("$T/demo.mp4") ;; render-demo) ;; *) in=("$T/demo.bvh") ;; esac
  # shellcheck disable=SC2086
  msg=$(cd "$T" && "$KIRE" "$cmd" "${in[@]}" $rest -q 2>&1); rc=$?
  [[ $rc == 2 && $msg == *"ending in"* || $rc == 2 && $msg == *"Kire writes"* ]] && [[ -z $(files_except "$T" demo.mp4 demo.bvh) ]] && ok ||
    { bad "$cmd $rest: exit $rc, '$msg'"; rm -f "$T"/x.*; }
done
"$KIRE" convert "$T/demo.bvh" -o "$T/named.out" --format vmd -q && ok || bad "--format vmd with a free name"
"$KIRE" convert "$T/demo.bvh" -o "$T/x.bvh" --format vmd -q 2>/dev/null; [[ $? == 2 && ! -e "$T/x.bvh" ]] && ok || bad "--format vmd onto .bvh"
rm -f "$T/named.out"

# ---- only regular files are replaced, and the no-overwrite refusal is atomic ----
cp "$T/demo.bvh" "$T/other.bvh"
ln -s other.bvh "$T/link.bvh"
mkfifo "$T/fifo.bvh"
for target in link.bvh fifo.bvh; do
  msg=$("$KIRE" resample "$T/demo.bvh" -o "$T/$target" --fps 60 --force -q 2>&1); rc=$?
  [[ $rc == 3 && ( -L "$T/$target" || -p "$T/$target" ) ]] && cmp -s "$T/other.bvh" "$T/demo.bvh" && ok ||
    bad "--force onto a $target: exit $rc, '$msg'"
done
wins=0
for i in 1 2 3 4 5 6 7 8 9 10; do
  rm -f "$T/race.bvh"
  "$KIRE" resample "$T/demo.bvh" -o "$T/race.bvh" --fps 60 -q 2>/dev/null & p1=$!
  "$KIRE" resample "$T/demo.bvh" -o "$T/race.bvh" --fps 50 -q 2>/dev/null & p2=$!
  wait $p1; a=$?; wait $p2; b=$?
  [[ ( $a == 0 && $b == 7 ) || ( $a == 7 && $b == 0 ) ]] && wins=$((wins+1))
done
[[ $wins == 10 ]] && ok || bad "two runs on one new output: exactly one succeeded in $wins of 10"
rm -f "$T/race.bvh" "$T/link.bvh" "$T/other.bvh"

# ---- inputs: pipes and devices are refused without reading them ----
ln -s /dev/zero "$T/zero.bvh"
start=$(date +%s.%N)
msg=$(timeout 10 "$KIRE" emphasize "$T/zero.bvh" -o "$T/z.bvh" -q 2>&1); rc=$?
el=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { print e - s }')
[[ $rc == 3 && $msg == *"not a file"* && $(awk -v e="$el" 'BEGIN { print (e < 2) }') == 1 ]] && ok || bad "a link to /dev/zero: exit $rc in ${el}s, '$msg'"
msg=$(timeout 10 "$KIRE" emphasize "$T/fifo.bvh" -o "$T/z.bvh" -q 2>&1); rc=$?
[[ $rc == 3 && $msg == *"pipe"* ]] && ok || bad "a FIFO as input: exit $rc, '$msg'"
rm -f "$T/zero.bvh" "$T/fifo.bvh"

# ---- BVH files Kire must read, refuse, or never write ----
python3 - "$T" <<'EOF'
import re, sys
T = sys.argv[1]
s = open(T + '/demo.bvh').read()
head, motion = s.split('MOTION\n')
lines = motion.rstrip('\n').split('\n')
frames = lines[2:]
def write(name, text): open(T + '/' + name, 'w').write(text)
write('bom.bvh', '\ufeff' + s)
big = frames[0].split(); big[4] = '1e308'
write('huge.bvh', head + 'MOTION\n' + '\n'.join(lines[:2] + [' '.join(big)] + frames[1:]) + '\n')
write('tiny.bvh', head + 'MOTION\n' + '\n'.join([lines[0], 'Frame Time: 1e-300'] + frames) + '\n')
write('zero.bvh', re.sub(r'OFFSET [-0-9.e ]+', 'OFFSET 0 0 0', head) + 'MOTION\n' + motion)
long = 'あ' * 40  # 120 bytes of UTF-8: cut to fewer than 64, on a character boundary
write('long.bvh', head.replace('ROOT Hips', 'ROOT ' + long, 1) + 'MOTION\n' + motion)
write('ctrl.bvh', 'HIERARCHY\nROOT \x1b[31mHips\n{\n\tOFFSET 0 0 0\n\x07\x1b]0;pwned\x07\n')
# For the signal tests below: the demo motion looped to 144,000 frames (about 90 MB).
loop = (frames + frames[::-1]) * 600
write('long_motion.bvh', head + 'MOTION\nFrames: %d\n%s\n' % (len(loop), lines[1]) + '\n'.join(loop) + '\n')
EOF
"$KIRE" emphasize "$T/bom.bvh" -o "$T/bom_out.bvh" -q && ok || bad "a BVH starting with a UTF-8 BOM"
msg=$("$KIRE" emphasize "$T/huge.bvh" -o "$T/h.bvh" -q 2>&1); rc=$?
[[ $rc == 4 && $msg == *"huge.bvh:"*"1e308"* && ! -e "$T/h.bvh" ]] && ok || bad "a value of 1e308: exit $rc, '$msg'"
msg=$("$KIRE" emphasize "$T/tiny.bvh" -o "$T/h.bvh" -q 2>&1); rc=$?
[[ $rc == 4 && $msg == *"frame time"* && ! -e "$T/h.bvh" ]] && ok || bad "a frame time of 1e-300: exit $rc, '$msg'"
msg=$("$KIRE" emphasize "$T/zero.bvh" -o "$T/h.bvh" -q 2>&1); rc=$?
[[ $rc == 4 && $msg == *"OFFSETs are zero"* && ! -e "$T/h.bvh" ]] && ok || bad "a skeleton of zero offsets: exit $rc, '$msg'"
"$KIRE" emphasize "$T/long.bvh" -o "$T/long_out.bvh" -q || bad "a long UTF-8 joint name"
name=$(grep -m1 '^ROOT' "$T/long_out.bvh" | cut -c6-)
[[ ${#name} -ge 1 ]] && printf '%s' "$name" | iconv -f UTF-8 -t UTF-8 >/dev/null 2>&1 && [[ $(printf '%s' "$name" | wc -c) -lt 64 ]] && ok ||
  bad "the long name was cut inside a character: '$name'"
msg=$("$KIRE" emphasize "$T/ctrl.bvh" -o "$T/h.bvh" -q 2>&1); rc=$?
[[ $rc == 4 && $msg != *$'\x1b'* && $msg != *$'\x07'* ]] && ok || bad "control bytes of a bad file reached the terminal: '$msg'"
for f in bom huge tiny zero long ctrl; do rm -f "$T/$f.bvh"; done
rm -f "$T"/bom_out.bvh "$T"/long_out.bvh
# What Kire writes, Kire and any JSON parser read: stats of a motion with a still limb.
"$KIRE" emphasize "$T/demo.bvh" -o "$T/e.bvh" --stats "$T/e.json" -q || bad "emphasize with stats"
python3 -c "import json,sys; json.load(open(sys.argv[1]), parse_constant=lambda c: sys.exit('non-JSON ' + c))" "$T/e.json" && ok ||
  bad "the stats file is not JSON"
"$KIRE" emphasize "$T/e.bvh" -o "$T/e2.bvh" -q && ok || bad "Kire cannot read back its own BVH"
rm -f "$T"/e.bvh "$T"/e.json "$T"/e2.bvh

# ---- misleading messages ----
msg=$("$KIRE" convert "$T/demo.mp4" -o "$T/s.bvh" --start 100 -q 2>&1); rc=$?
[[ $rc == 2 && $msg == *"past the end"* ]] && ok || bad "--start past the end: exit $rc, '$msg'"

# ---- kire COMMAND --help, and the video options on every video command ----
for cmd in convert emphasize blocks resample landmarks score render-demo; do
  out=$("$KIRE" "$cmd" --help 2>&1); rc=$?
  [[ $rc == 0 && $out == "usage: kire $cmd"* ]] && ok || bad "kire $cmd --help: exit $rc, '$out'"
done
"$KIRE" blocks "$T/demo.mp4" --stats "$T/b.json" --start 0.5 --end 1.5 --threads 1 --backend xnnpack --model lite -q &&
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if 25 <= d['frames'] <= 35 else 'frames %d' % d['frames'])" "$T/b.json" &&
  ok || bad "kire blocks with --start --end --threads --backend --model"
rm -f "$T/b.json"

# ---- signals: every command stops within a second, exit 130, nothing left ----
signals=(
  "INT convert demo.mp4 -o sig.bvh --landmarks sig.json --overlay sig.mp4 --backend reference"
  "TERM landmarks demo.mp4 -o sig.json --backend reference"
  "TERM blocks demo.mp4 --stats sig.json --plot sig.png --backend reference"
  "INT emphasize long_motion.bvh -o sig.bvh --stats sig.json --plot sig.png"
  "TERM blocks long_motion.bvh --stats sig.json --plot sig.png"
  "TERM resample long_motion.bvh -o sig.bvh --fps 120"
  "INT convert long_motion.bvh -o sig.vmd"
  "TERM render-demo -o sig.mp4 --truth sig.json --seconds 120"
)
for entry in "${signals[@]}"; do
  read -r sig cmd rest <<< "$entry"
  # shellcheck disable=SC2086
  (cd "$T" && exec "$KIRE" "$cmd" $rest -q) 2>/dev/null & pid=$!
  # Signalled half a second in: the handlers are in place from main's start, and every command
  # above runs longer (blocks on long_motion.bvh takes 1.2 s on a 2-core machine, where a
  # signal at 1.2 s sometimes came after it had finished).
  sleep 0.5
  t0=$(date +%s.%N)
  kill -"$sig" $pid; wait $pid; rc=$?
  el=$(awk -v s="$t0" -v e="$(date +%s.%N)" 'BEGIN { print e - s }')
  left=$(files_except "$T" demo.mp4 demo.bvh long_motion.bvh)
  [[ $rc == 130 && -z $left && $(awk -v e="$el" 'BEGIN { print (e < 1) }') == 1 ]] && ok ||
    { bad "SIG$sig to $cmd $rest: exit $rc after ${el}s, left: $left"; rm -f "$T"/sig.* "$T"/.sig*; }
done

no_temp "$T" && ok || bad "temporary files left behind"
echo "$pass passed, $failn failed"
[[ $failn -eq 0 ]]
