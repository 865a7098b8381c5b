#!/bin/bash
# Fingerprint of what settle3d writes: runs a fixed set of commands (run, export in every format,
# analyze, render, mesh exact/Steiner/window, diagenesis, properties) and prints one
# "sha256  path" line per file written. Refactors that promise the same outputs compare two
# binaries' fingerprints (issue 27):
#
#   scripts/output_fingerprint.sh OLD_BIN /tmp/fp_old > old.txt
#   scripts/output_fingerprint.sh build/tools/settle3d /tmp/fp_new > new.txt
#   diff old.txt new.txt
#
# Timings, memory figures and the program's own version vary from run to run: in .json files,
# lines whose key names a time or memory are left out of the hash; in pack.s3d the run's elapsed
# seconds and the checksum over them are (docs/pack_file.md); the rest is hashed as written.
set -euo pipefail
bin=$(realpath "$1")
out=$2
repo=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$out" && mkdir -p "$out" && cd "$out"

cat > three_types.toml <<'EOF'
[box]
size = [2.0, 2.0, 2.0]

[run]
seed = 3
max_grains = 60
refinement = 1
processes = ["translation", "rotation"]

[[grain]]
type = "quartz"
density = 2.65
mass_percent = { medium_sand = 60.0 }

[[grain]]
type = "feldspar"
density = 2.56
mass_percent = { medium_sand = 25.0 }

[[grain]]
type = "mica"
density = 2.8
mass_percent = { medium_sand = 15.0 }
EOF

q="--quiet --threads 1"  # one thread: the work counters in pack.s3d and report.json repeat too
# Binaries before `run --outputs` (3f7010f) always wrote pack.obj and pack.wrl: run them without it.
if "$bin" run --help | grep -q -- --outputs; then
  outputs() { echo "--outputs $1"; }
else
  outputs() { :; }
fi
"$bin" run three_types.toml -o three $q $(outputs obj,wrl,vtp) > /dev/null
"$bin" run "$repo/scenes/quartz_medium_tr_periodic.toml" -o periodic $q > /dev/null
"$bin" run "$repo/scenes/spheres_periodic.toml" -o spheres $q > /dev/null
"$bin" run "$repo/scenes/quartz_feldspar_mica_medium_trs.toml" -o trs $q $(outputs none) \
  --max-grains 150 > /dev/null
"$bin" run "$repo/scenes/fining_upward_tr.toml" -o layered $q $(outputs none) --max-grains 400 > /dev/null

for p in three periodic; do
  for f in obj wrl stl stla vtp csv; do
    "$bin" export $p/pack.s3d --format $f -o export_$p.$f > /dev/null
  done
  "$bin" export $p/pack.s3d --format poly -o export_$p.poly > /dev/null
  "$bin" export $p/pack.s3d --format poly --raw -o export_${p}_raw.poly > /dev/null 2>&1
  "$bin" export $p/pack.s3d --format raw --voxel 0.02 --labels grain -o export_${p}_raw > /dev/null
  "$bin" analyze $p/pack.s3d -o analysis_$p > /dev/null
  "$bin" render $p/pack.s3d -o render_$p.png > /dev/null 2>&1 || true
done

"$bin" mesh three/pack.s3d -o mesh_exact --merge-radius 0.004 > /dev/null
"$bin" mesh three/pack.s3d -o mesh_steiner --surfaces steiner > /dev/null
"$bin" mesh three/pack.s3d -o mesh_auto > /dev/null
"$bin" mesh periodic/pack.s3d -o mesh_window --window 0.5,1.5,0.3,1.3,0.5,1.5 > /dev/null

"$bin" diagenesis periodic/pack.s3d -o diag --voxel 0.03 --porosity 0.25 > /dev/null
# Binaries before the petrophysics issues (0be97b4 and earlier) have no `properties`.
if "$bin" --help | grep -q "^  properties"; then
  "$bin" properties diag/diagenesis.mhd -o props_image --quiet --fields --window 20,60,20,60,20,60 --compute permeability,formation_factor,thermal,elastic > /dev/null
  "$bin" properties periodic/pack.s3d -o props_pack --voxel 0.04 --quiet --axes x,y > /dev/null
fi

# Hash every file, JSON without its timing and memory lines.
find . -type f ! -name '*.toml' | LC_ALL=C sort | while read -r f; do
  case "$f" in
    *.json)
      h=$(grep -v -E '"[^"]*(seconds|_s"|per_s|time|elapsed|memory|_mb|version|date|threads)[^"]*"' "$f" |
          sha256sum | cut -d' ' -f1) ;;
    *.s3d)
      h=$(/usr/bin/python3 - "$f" <<'PY'
import hashlib, struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
at = 24                                   # magic, version, reserved, body size
for _ in range(2):                        # scene text, scene path
    at += 8 + struct.unpack_from("<Q", b, at)[0]
at += 12 * 8                              # seed, max_grains, ten counters
b[at:at + 8] = bytes(8)                   # elapsed_s
b[-8:] = bytes(8)                         # checksum
print(hashlib.sha256(b).hexdigest())
PY
) ;;
    *) h=$(sha256sum "$f" | cut -d' ' -f1) ;;
  esac
  echo "$h  ${f#./}"
done
