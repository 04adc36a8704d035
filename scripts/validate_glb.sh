#!/usr/bin/env bash
# The Khronos glTF-Validator on every model.glb isodecal exports for the example projects, and
# for material decals on the shared models where ../shared/models is checked out: 0 errors each.
# usage: scripts/validate_glb.sh ISODECAL_BINARY WORK_DIR
set -euo pipefail
bin=$(realpath "$1")
work=$(realpath -m "$2")
cd "$(dirname "$0")/.."
rm -rf "$work"
mkdir -p "$work"
# Pinned: the validator's verdicts are what CI holds the exports to.
npm install --silent --no-audit --no-fund --prefix "$work/npm" gltf-validator@2.0.0-dev.3.10 >/dev/null
export GLTF_VALIDATOR="$work/npm/node_modules/gltf-validator"
glbs=()
for project in projects/*.ron; do
  name=$(basename "$project" .ron)
  # An example on a model from ../shared (the car livery) needs that folder.
  model=$(sed -n 's/^ *model: "\(.*\)",$/\1/p' "$project")
  if [ ! -e "projects/$model" ]; then
    echo "validate_glb: $name skipped, its model $model is not here" >&2
    continue
  fi
  "$bin" export "$project" --glb --out "$work/$name" >/dev/null
  glbs+=("$work/$name/model.glb")
done
models=../shared/models
if [ -d "$models" ]; then
  # Relief, ORM and emission on models made by others (the duck and the car on unique layouts;
  # the car's on its near door: a frame at its middle met only a floor seen edge-on).
  "$bin" export --model "$models/duck.glb" --decal-normal assets/panel-normal.png \
    --decal-orm assets/panel-orm.png --center 2,0.55,0 --view -1,0,0 --up 0,1,0 --size 0.5,0.5 \
    --unique-layout auto --glb --out "$work/duck" >/dev/null
  "$bin" export --model "$models/can.glb" --decal-normal assets/panel-normal.png \
    --decal-emissive assets/sign-emissive.png --center 0,0.005,0.1 --view 0,0,-1 --up 0,1,0 \
    --size 0.04,0.06 --glb --out "$work/can" >/dev/null
  "$bin" export --model "$models/car.glb" --decal assets/sign.png \
    --decal-normal assets/panel-normal.png --decal-emissive assets/sign-emissive.png \
    --center 20,70,300 --view 0,0,-1 --up 0,1,0 --size 60,30 --unique-layout auto --glb \
    --out "$work/car" >/dev/null
  glbs+=("$work/duck/model.glb" "$work/can/model.glb" "$work/car/model.glb")
fi
node scripts/validate_glb.js "${glbs[@]}"
