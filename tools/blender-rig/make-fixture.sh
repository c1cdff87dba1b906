#!/usr/bin/env bash
# Makes tests/fixtures/blender_rig.glb: the bundled (synthetic) sample skeleton, its joints
# renamed as an Unreal-style game rig (pelvis, thigh_l, calf_l, spine_01, upperarm_r, …),
# imported into Blender as a BVH and exported by Blender's own glTF exporter with a skinned
# mesh (bvh_to_glb.py). Needs `mograph` (cargo build --release --features cli) and Blender 3.x
# with numpy (Debian: apt-get install blender python3-numpy).
#
#   bash tools/blender-rig/make-fixture.sh [OUT.glb]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-tests/fixtures/blender_rig.glb}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mograph="${MOGRAPH:-${CARGO_TARGET_DIR:-target}/release/mograph}"
"$mograph" convert --skeleton assets/mocap/sample/sample.asf \
    --motion assets/mocap/sample/sample_walk_01.amc --out "$tmp/sample.bvh"
python3 - "$tmp/sample.bvh" "$tmp/rig.bvh" <<'PY'
import re, sys
side = {"hipjoint": "hip", "femur": "thigh", "tibia": "calf", "foot": "foot", "toes": "ball",
        "clavicle": "clavicle", "humerus": "upperarm", "radius": "lowerarm", "wrist": "wrist",
        "hand": "hand", "fingers": "middle_01", "thumb": "thumb_01"}
centre = {"root": "pelvis", "lowerback": "spine_01", "upperback": "spine_02",
          "thorax": "spine_03", "lowerneck": "neck_01", "upperneck": "neck_02", "head": "head"}
rename = lambda n: centre.get(n) or f"{side[n[1:]]}_{n[0]}"
head, motion = open(sys.argv[1]).read().split("MOTION", 1)
head = re.sub(r"(ROOT|JOINT) (\w+)", lambda m: f"{m.group(1)} {rename(m.group(2))}", head)
open(sys.argv[2], "w").write(head + "MOTION" + motion)
PY
blender -b --python-exit-code 1 -P tools/blender-rig/bvh_to_glb.py -- "$tmp/rig.bvh" "$out" 0.01
