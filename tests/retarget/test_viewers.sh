#!/usr/bin/env bash
# A GENEA 2022 motion (random poses) retargeted by `transgesture retarget` onto the
# Mixamo-style fixture, then opened by an outside oracle that must reproduce our forward
# kinematics (tg_fk_reference fk) at a few frames: Blender's BVH importer (blender_check.py)
# or three.js's BVHLoader (three_fk.mjs). A missing blender, node or three fails the test.
#   test_viewers.sh blender|three CLI FK_REFERENCE TARGET.bvh SOURCE_DIR
set -euo pipefail
[ $# -eq 5 ] || { echo "usage: $0 blender|three CLI FK_REFERENCE TARGET.bvh SOURCE_DIR" >&2; exit 2; }
mode=$1 cli=$2 fkref=$3 target=$4 src=$5
dir=$(mktemp -d "${TMPDIR:-/tmp}/tg_viewers_XXXXXX")
trap 'rm -rf "$dir"' EXIT
"$fkref" genea "$dir/genea.bvh"
"$cli" retarget --in "$dir/genea.bvh" --to "$target" --out "$dir/out.bvh"
"$fkref" fk "$dir/out.bvh" "$dir/ref.json" 0 7 18 29
joints=$(grep -cE '^[[:space:]]*(ROOT|JOINT)[[:space:]]' "$target")
case $mode in
  blender)
    command -v blender >/dev/null || { echo "test_viewers: blender not found (Debian blender; scripts/setup)" >&2; exit 1; }
    out=$(blender -b --factory-startup --python-exit-code 1 --python "$src/tests/retarget/blender_check.py" \
          -- "$dir/out.bvh" "$dir/ref.json" "$joints" 2>&1) || { echo "$out"; exit 1; }
    echo "$out" | grep blender_check
    # Blender may print a Python error and still exit 0 on some paths: demand the summary.
    echo "$out" | grep -q '^blender_check: .* worst position error' || { echo "$out"; exit 1; } ;;
  three)
    command -v node >/dev/null || { echo "test_viewers: node not found (Debian nodejs; scripts/setup)" >&2; exit 1; }
    node "$src/tests/retarget/three_fk.mjs" "$dir/out.bvh" "$dir/ref.json" "$joints" "$src/viewer" ;;
  *) echo "test_viewers: unknown mode $mode" >&2; exit 2 ;;
esac
