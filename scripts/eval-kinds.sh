#!/usr/bin/env bash
# The bundled depth model on each world kind's held-out drives: renders a small version-2
# dataset on the model's own cylinder (512×128, ±45°), runs `cylstereo depth` (the product's
# path: mirror averaging, guided upsampling) on every held-out frame, and evaluates per kind.
#
#   scripts/baseline-kinds.sh OUT [ASSETS] [WEIGHTS]
#
# OUT gets data/ (the dataset), pred/ (predicted depth, mirroring data/test/) and eval.json.
# ASSETS is a folder from scripts/fetch-synth-assets.sh (optional); WEIGHTS a .safetensors
# file (default: the bundled model).
set -euo pipefail
out=${1:?usage: scripts/baseline-kinds.sh OUT [ASSETS] [WEIGHTS]}
assets=${2:-}
weights=${3:-}
bin=${CYLSTEREO:-cylstereo}
mkdir -p "$out"
if [ ! -f "$out/data/dataset.json" ]; then
  "$bin" synth --worlds town,indoor,nature --towns 2 --drives 2 --frames 40 --size 512x128 \
    --h-max 1 --fov 360 --seed 1 ${assets:+--assets "$assets"} -o "$out/data"
fi
n=0
for rgb in "$out"/data/test/*/fov360/rgb/*.png; do
  rel=${rgb#"$out/data/test/"}
  pred="$out/pred/${rel%/rgb/*}/depth/$(basename "${rgb%.png}").exr"
  mkdir -p "$(dirname "$pred")"
  [ -f "$pred" ] || "$bin" depth "$rgb" --projection cylinder --h-max 1 --band-only \
    ${weights:+--weights "$weights"} -o "$pred" 2>/dev/null
  n=$((n + 1))
done
echo "$n held-out frames predicted"
"$bin" eval depth --pred "$out/pred" --gt "$out/data/test" --within fov360 --json "$out/eval.json" --force
