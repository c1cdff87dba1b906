#!/usr/bin/env bash
# Makes tests/fixtures/cmu16_draco_character.glb: a game character shaped like a third party's
# download (issue 27): three clips cut from CMU subject 16 (idle, walk, run) sampled at 24 fps,
# under a control rig's helper bones, its mesh Draco-compressed (KHR_draco_mesh_compression,
# required), so its vertex weights cannot be read without a Draco decoder and Bevy's glTF
# loader cannot load its scene. Needs what make-character.sh needs, and DracoPy
# (pip install DracoPy numpy).
#
#   bash tools/blender-rig/make-draco-character.sh [OUT.glb]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-tests/fixtures/cmu16_draco_character.glb}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
FPS=24 CLIPS="idle walk run" bash tools/blender-rig/make-character.sh "$tmp/character.glb"
python3 tools/blender-rig/draco_mesh.py "$tmp/character.glb" "$out"
