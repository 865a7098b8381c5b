#!/usr/bin/env bash
# Quick start 1: set up, build, and settle the default scene; prints where pack and report are.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/build.sh" --target settle3d
out="$root/out/default"
"$root/build/tools/settle3d" run "$root/scenes/default.toml" -o "$out" "$@"
