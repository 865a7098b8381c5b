#!/usr/bin/env bash
# Runs every fuzz target of a sanitize build (CMakePresets.json, preset "sanitize") for SECONDS
# each, from a seed corpus made here: the scenes in scenes/, a small pack and its binary STL,
# ASCII STL and MetaImage exports, the OBJ files of scenes/shapes/. Findings (crash-*, leak-*,
# timeout-*, oom-* inputs) are kept in BUILD/fuzz/findings/ and the script fails.
#   tests/fuzz/run_fuzz.sh BUILD [SECONDS]     # CI: 25; a long run: 3600 (docs/validation.md)
set -euo pipefail
build="$(cd "$1" && pwd)"
seconds="${2:-25}"
root="$(cd "$(dirname "$0")/../.." && pwd)"
work="$build/fuzz"
rm -rf "$work/seeds" "$work/scratch"
mkdir -p "$work/seeds"/{scene,pack,shape_file,metaimage} "$work/corpus"/{scene,pack,shape_file,metaimage} \
         "$work/findings" "$work/scratch"

# Seeds.
cp "$root"/scenes/*.toml "$work/seeds/scene/"
cat > "$work/scratch/small.toml" <<'TOML'
[box]
size = [0.6, 0.6, 0.6]
[run]
seed = 3
max_grains = 12
processes = ["translation", "rotation"]
[[grain]]
type = "quartz"
fractions = [{ min = 0.1, max = 0.2, mass_percent = 100.0 }]
TOML
settle3d="$build/tools/settle3d"
"$settle3d" run "$work/scratch/small.toml" -o "$work/scratch/run" --quiet
cp "$work/scratch/run/pack.s3d" "$work/seeds/pack/small.s3d"
"$settle3d" export "$work/scratch/run/pack.s3d" --format stl -o "$work/scratch/pack.stl"
"$settle3d" export "$work/scratch/run/pack.s3d" --format stla -o "$work/scratch/pack_ascii.stl"
{ printf '\001'; cat "$work/scratch/pack.stl"; } > "$work/seeds/shape_file/binary.stl"
{ printf '\001'; cat "$work/scratch/pack_ascii.stl"; } > "$work/seeds/shape_file/ascii.stl"
for obj in "$root"/scenes/shapes/*.obj; do
  { printf '\000'; cat "$obj"; } > "$work/seeds/shape_file/$(basename "$obj")"
done
"$settle3d" export "$work/scratch/run/pack.s3d" --format raw --voxel 0.05 -o "$work/scratch/image.raw" > /dev/null
sed 's/^ElementDataFile = .*/ElementDataFile = image.raw/' "$work/scratch/image.mhd" > "$work/scratch/seed.mhd"
{ cat "$work/scratch/seed.mhd"; printf '\000'; cat "$work/scratch/image.raw"; } > "$work/seeds/metaimage/image"

# Runs: the corpus grows from the seeds and is kept between runs of the same build.
status=0
for target in scene pack shape_file metaimage; do
  log="$work/fuzz_$target.log"
  if ! (cd "$work/findings" && TMPDIR="$work/scratch" ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -malloc_limit_mb=1024 -artifact_prefix="$work/findings/${target}-" -print_final_stats=1 \
        "$work/corpus/$target" "$work/seeds/$target" > "$log" 2>&1); then
    echo "fuzz_$target: FINDING (see $log and $work/findings/)" >&2
    tail -40 "$log" >&2
    status=1
  else
    echo "fuzz_$target: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') inputs in ${seconds} s, no finding"
  fi
done
exit $status
