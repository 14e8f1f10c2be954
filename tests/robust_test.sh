#!/usr/bin/env bash
# robust_test.sh — what phones and users hand Kire, on clips this test makes
# from Kire's own demo render: a person entering late and leaving early, a
# one-frame video, a still image, 4K, a cropped (partly out of frame) person,
# rotation metadata, variable frame rate, two people, a truncated file, audio
# only, corrupt models, unwritable output, SIGTERM. Each gives a correct
# result or one error line with its documented exit code and no output.
set -u
KIRE="$1"
T=$(mktemp -d /tmp/kire-robust-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
ok() { pass=$((pass+1)); }
bad() { echo "FAIL: $*"; failn=$((failn+1)); }
ff() { ffmpeg -v error -y "$@" </dev/null || bad "ffmpeg $*"; }
frames_in() { grep -m1 '^Frames:' "$1" | awk '{print $2}'; }
no_temp() { ! ls -a "$T" | grep -q '\.kire-'; }

"$KIRE" render-demo -o "$T/demo.mp4" --seconds 2 --force || bad "render-demo"

# Late entry, early exit: 1 s of empty room before, 0.5 s after.
ff -f lavfi -i "color=c=0xd6d0c4:s=640x480:r=30:d=1" -f lavfi -i "color=c=0xd6d0c4:s=640x480:r=30:d=0.5" -i "$T/demo.mp4" \
   -filter_complex "[0][2][1]concat=n=3:v=1[v]" -map "[v]" -pix_fmt yuv420p "$T/late.mp4"
msg=$("$KIRE" convert "$T/late.mp4" -o "$T/late.bvh" 2>&1) && ok || bad "late entry: $msg"
n=$(frames_in "$T/late.bvh")
[[ "$msg" == *"(frames 3"* && $n -ge 103 && $n -le 106 ]] && ok || bad "late entry: summary '$msg', $n BVH frames (expected the video's 105, poses held)"
"$KIRE" convert "$T/late.mp4" -o "$T/late_trim.bvh" -q --trim || bad "late entry --trim"
n=$(frames_in "$T/late_trim.bvh")
[[ $n -ge 55 && $n -le 61 ]] && ok || bad "late entry --trim: $n BVH frames (expected the 60 with the person)"

# One frame, and a still image.
ff -i "$T/demo.mp4" -frames:v 1 "$T/one.mp4"
"$KIRE" convert "$T/one.mp4" -o "$T/one.bvh" -q && [[ $(frames_in "$T/one.bvh") == 1 ]] && ok || bad "one-frame video"
ff -i "$T/demo.mp4" -frames:v 1 "$T/one.png"
"$KIRE" convert "$T/one.png" -o "$T/png.bvh" -q && [[ $(frames_in "$T/png.bvh") == 1 ]] && ok || bad "still image"

# 4K.
"$KIRE" render-demo -o "$T/4k.mp4" --seconds 0.5 --size 3840x2160 --force || bad "render 4K"
"$KIRE" convert "$T/4k.mp4" -o "$T/4k.bvh" -q && [[ $(frames_in "$T/4k.bvh") -ge 14 ]] && ok || bad "4K input"

# Partly out of frame: the legs cut off below the knees.
ff -i "$T/demo.mp4" -vf crop=640:330:0:0 "$T/crop.mp4"
"$KIRE" convert "$T/crop.mp4" -o "$T/crop.bvh" -q && ok || bad "person partly out of frame"

# Phone rotation metadata: the same clip stored sideways with a 90-degree display matrix.
ff -i "$T/demo.mp4" -vf transpose=2 "$T/side.mp4"
ff -i "$T/side.mp4" -c copy -metadata:s:v:0 rotate=90 "$T/rot.mp4"
"$KIRE" landmarks "$T/rot.mp4" -o "$T/rot.json" -q && grep -q '"width": 640' "$T/rot.json" && ok || bad "rotation metadata"
"$KIRE" convert "$T/rot.mp4" -o "$T/rot.bvh" -q && ok || bad "convert rotated"

# Variable frame rate: the BVH still has uniform frames over the clip's duration.
ff -i "$T/demo.mp4" -vf "settb=1/1000,setpts='if(lt(N\,30)\,N*33\,990+(N-30)*50)/1000/TB'" -fps_mode vfr -enc_time_base 1/1000 "$T/vfr.mkv"
"$KIRE" convert "$T/vfr.mkv" -o "$T/vfr.bvh" --fps 30 -q && n=$(frames_in "$T/vfr.bvh") && [[ $n -ge 70 && $n -le 80 ]] && ok || bad "variable frame rate ($n frames)"

# Two people side by side: one is followed throughout (no jumps of the hips).
ff -i "$T/demo.mp4" -i "$T/demo.mp4" -filter_complex "[0][1]hstack" "$T/two.mp4"
"$KIRE" convert "$T/two.mp4" -o "$T/two.bvh" -q || bad "two people"
awk '/^Frame Time/ {m=1; next} m { if (NR > 1 && prev != "") { d = $1 - prev; if (d < 0) d = -d; if (d > 30) j++ } prev = $1 } END { exit j > 0 }' "$T/two.bvh" && ok || bad "two people: the hips jump between people"

# Truncated file: converts what is there, or a format error; never a crash.
head -c $(( $(stat -c %s "$T/demo.mp4") / 2 )) "$T/demo.mp4" > "$T/cut.mp4"
"$KIRE" convert "$T/cut.mp4" -o "$T/cut.bvh" -q 2>/dev/null; rc=$?
[[ $rc == 0 || $rc == 4 ]] && ok || bad "truncated video exit $rc"

# Audio only.
ff -f lavfi -i "sine=frequency=440:duration=1" "$T/audio.m4a"
msg=$("$KIRE" convert "$T/audio.m4a" -o "$T/a.bvh" 2>&1); rc=$?
[[ $rc == 4 && "$msg" == *"no video stream"* && ! -e "$T/a.bvh" ]] && ok || bad "audio only: $rc $msg"

# Corrupt model files.
mkdir -p "$T/models"
head -c 100000 /dev/urandom > "$T/models/pose_detection.tflite"
cp "$T/models/pose_detection.tflite" "$T/models/pose_landmark_full.tflite"
msg=$("$KIRE" convert "$T/demo.mp4" -o "$T/m.bvh" --models "$T/models" 2>&1); rc=$?
[[ $rc == 5 && $(echo "$msg" | wc -l) == 1 && ! -e "$T/m.bvh" ]] && ok || bad "corrupt model: $rc $msg"

# Unwritable output folder.
msg=$("$KIRE" convert "$T/demo.mp4" -o /proc/kire-test.bvh 2>&1); rc=$?
[[ $rc == 3 && $(echo "$msg" | wc -l) == 1 ]] && ok || bad "unwritable output: $rc $msg"

# SIGTERM mid-run: prompt exit, no output, no temporary files.
"$KIRE" convert "$T/4k.mp4" -o "$T/term.bvh" --overlay "$T/term.mp4" --backend reference -q & pid=$!
sleep 2; kill -TERM $pid; wait $pid; rc=$?
[[ $rc == 130 && ! -e "$T/term.bvh" && ! -e "$T/term.mp4" ]] && no_temp && ok || bad "SIGTERM: exit $rc"

no_temp && ok || bad "temporary files left behind"
echo "$pass passed, $failn failed"
[[ $failn -eq 0 ]]
