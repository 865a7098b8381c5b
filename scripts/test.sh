#!/usr/bin/env bash
# Quick start 2: set up, build, and run the whole test suite; then the sanitizer build (Clang,
# AddressSanitizer + UndefinedBehaviorSanitizer, CMakePresets.json "sanitize") runs the tests but
# the long studies, and a short fuzz run of the readers (docs/validation.md, "Sanitizers and
# fuzzing"). SETTLE3D_SKIP_SANITIZE=1 skips that second part (a quick local check).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
# The consumers of the exports (tests/consumers): VTK's Python readers, meshio, TetGen; and
# Snakemake for the sweep workflow (tests/workflow); pytest for the Python module (tests/python);
# OpenFOAM's simpleFoam for the permeability check (tests/consumers/openfoam_check.py); Clang and
# its sanitizer and libFuzzer runtimes for the sanitize build.
"$root/scripts/setup.sh" python3-numpy python3-vtk9 python3-meshio tetgen snakemake python3-pytest python3-scipy python3-matplotlib openfoam \
  clang libclang-rt-14-dev
"$root/scripts/build.sh"
jobs="$(nproc 2>/dev/null || echo 2)"
cd "$root/build"
ctest --output-on-failure -j "$jobs" "$@"

if [ "${SETTLE3D_SKIP_SANITIZE:-0}" != 1 ]; then
  cd "$root"
  cmake --preset sanitize >/dev/null
  cmake --build --preset sanitize -j "$jobs"
  ctest --preset sanitize-fast -j "$jobs"
fi
