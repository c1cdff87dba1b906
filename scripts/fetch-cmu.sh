#!/usr/bin/env bash
# Downloads CMU subject 16 (walking, jogging, running, turns, stops: 58 trials, 17,691 frames at
# 120 Hz) from the CMU Graphics Lab Motion Capture Database into assets/mocap/cmu/16/.
#
# CMU: "This data is free for use in research projects. You may include this data in
# commercially-sold products, but you may not resell this data directly."
# The database was created with funding from NSF EIA-0196217.
#
#   scripts/fetch-cmu.sh [SUBJECT]      # default 16
set -euo pipefail
subject="${1:-16}"
base="http://mocap.cs.cmu.edu/subjects/${subject}"
dest="$(cd "$(dirname "$0")/.." && pwd)/assets/mocap/cmu/${subject}"
mkdir -p "$dest"
fetch() {
  if command -v curl >/dev/null 2>&1; then curl -fsSL -o "$2" "$1"
  elif command -v wget >/dev/null 2>&1; then wget -q -O "$2" "$1"
  else echo "fetch-cmu: needs curl or wget" >&2; exit 1; fi
}
echo "fetching ${base}/${subject}.asf"
fetch "${base}/${subject}.asf" "$dest/${subject}.asf"
count=0
for n in $(seq -w 1 99); do
  file="${subject}_${n}.amc"
  if fetch "${base}/${file}" "$dest/${file}.part" 2>/dev/null; then
    mv "$dest/${file}.part" "$dest/${file}"
    count=$((count + 1))
  else
    rm -f "$dest/${file}.part"
    # Trials are numbered without gaps: the first missing one ends the subject.
    break
  fi
done
echo "fetched ${subject}.asf and ${count} clips into ${dest}"
[ "$count" -gt 0 ]
