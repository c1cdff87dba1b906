#!/usr/bin/env bash
# Makes tests/fixtures/cmu16_character.glb: a game character made from real capture, the way a
# Blender pack looks (clips_to_glb.py): six clips cut from CMU subject 16 (an idle stand, a walk
# loop, a jog loop, a run loop, a 90-degree turn, a jump), sampled at 30 fps, on CMU 16's
# skeleton under a control rig's helper bones, with a skinned mesh. Needs `mograph` (cargo build
# --release --features cli), the capture (MOCAP_DIR, default ../shared/mocap/cmu) and Blender
# 3.x (Debian: apt-get install blender python3-numpy).
#
#   bash tools/blender-rig/make-character.sh [OUT.glb]
#
# FPS (default 30) samples the clips at another rate; CLIPS ("idle walk run", default all) keeps
# only the clips named (tools/blender-rig/make-draco-character.sh uses both).
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-tests/fixtures/cmu16_character.glb}"
cmu="${MOCAP_DIR:-../shared/mocap/cmu}/16"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mograph="${MOGRAPH:-${CARGO_TARGET_DIR:-target}/release/mograph}"
# name, trial, first and last frame (120 fps): what each clip is, by its root's ground speed.
clips=(
    "idle 16_32 0 130"      # standing before the walk starts (0.1 m/s)
    "walk 16_47 40 304"     # two cycles of a steady walk (1.3 m/s)
    "jog 16_36 0 188"       # a jog (2.7 m/s)
    "run 16_45 0 134"       # a run (4.0 m/s)
    "turn_left 16_17 0 517" # a walk turning 90 degrees left
    "jump 16_05 0 294"      # a forward jump from standing
)
specs=()
for c in "${clips[@]}"; do
    read -r name trial first last <<<"$c"
    if [ -n "${CLIPS:-}" ] && [[ " $CLIPS " != *" $name "* ]]; then
        continue
    fi
    "$mograph" convert --motion "$cmu/$trial.amc" --out "$tmp/$trial.bvh" >/dev/null
    specs+=("$name=$tmp/$trial.bvh:$first:$last")
done
blender -b --python-exit-code 1 -P tools/blender-rig/clips_to_glb.py -- "$out" "${FPS:-30}" "${specs[@]}"
