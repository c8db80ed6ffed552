#!/usr/bin/env bash
# The main job: install what is missing, configure, build, then run a virtual experiment on
# the embedded default sample (the short protocol, quick preset) into a new session directory
# under out/, and analyse it against the ground truth. Extra arguments go to `vmst run`.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$top/scripts/build.sh" release
cd "$top"
session="out/short-$(date +%Y%m%d-%H%M%S)"
./build/vmst run protocols/short.yaml -o "$session" "$@"
./build/vmst analyze "$session" --truth
echo "vmst: session in $session, analysis in $session/analysis" >&2
