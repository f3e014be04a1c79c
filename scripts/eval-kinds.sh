#!/usr/bin/env bash
# Depth models on each world kind's held-out drives, over the whole sphere: renders a small
# version-2 equirectangular dataset (1024×512, seed 7: worlds no training set of seed 0 holds),
# runs `cylstereo depth` (the product's path: mirror averaging, guided upsampling, the floor and
# ceiling planes beyond the network's band) on every held-out frame, and evaluates per kind in
# two elevation bands: 0–45° (the paper's band) and 45–75° (beyond it).
#
#   scripts/eval-kinds.sh OUT ASSETS [NAME=WEIGHTS ...]
#
# OUT gets data/ (the dataset, made once), NAME/pred/ (predicted depth mirroring data/test/),
# NAME/eval_0-45.json and NAME/eval_45-75.json. ASSETS is a folder from
# scripts/fetch-synth-assets.sh ("" for procedural worlds only); without NAME=WEIGHTS pairs the
# bundled model is evaluated as `default`.
set -euo pipefail
out=${1:?usage: scripts/eval-kinds.sh OUT ASSETS [NAME=WEIGHTS ...]}
assets=${2-}
shift 2 || shift $#
models=("$@")
[ ${#models[@]} -gt 0 ] || models=(default=)
bin=${CYLSTEREO:-cylstereo}
mkdir -p "$out"
if [ ! -f "$out/data/dataset.json" ]; then
  "$bin" synth --worlds town,indoor,nature --towns 2 --drives 4 --frames 20 --size 1024x512 \
    --projection equirect --fov 360 --seed 7 ${assets:+--assets "$assets"} -o "$out/data"
fi
for model in "${models[@]}"; do
  name=${model%%=*}
  weights=${model#*=}
  n=0
  for rgb in "$out"/data/test/*/fov360/rgb/*.png; do
    rel=${rgb#"$out/data/test/"}
    pred="$out/$name/pred/${rel%/rgb/*}/depth/$(basename "${rgb%.png}").exr"
    mkdir -p "$(dirname "$pred")"
    [ -f "$pred" ] || "$bin" depth "$rgb" --projection equirect ${weights:+--weights "$weights"} \
      -o "$pred" >/dev/null 2>&1
    n=$((n + 1))
  done
  echo "$name: $n held-out frames predicted"
  for band in 0:45 45:75; do
    "$bin" eval depth --pred "$out/$name/pred" --gt "$out/data/test" --within fov360 \
      --elevation "$band" --nan-is-far --json "$out/$name/eval_${band/:/-}.json" --force
  done
done
