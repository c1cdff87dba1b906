#!/usr/bin/env bash
# Validates .glb/.gltf files with the Khronos glTF-Validator, installed once from the npm
# registry into $GLTF_VALIDATOR_DIR (default ~/.cache/bevy_motion_graph/gltf-validator).
# Usage: tools/gltf-validator/validate.sh FILE...
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dir="${GLTF_VALIDATOR_DIR:-$HOME/.cache/bevy_motion_graph/gltf-validator}"
version=2.0.0-dev.3.10
if [ ! -f "$dir/node_modules/gltf-validator/package.json" ] ||
   ! grep -q "\"version\": \"$version\"" "$dir/node_modules/gltf-validator/package.json"; then
  mkdir -p "$dir"
  npm install --silent --no-audit --no-fund --prefix "$dir" "gltf-validator@$version" >&2
fi
NODE_PATH="$dir/node_modules" exec node "$here/validate.js" "$@"
