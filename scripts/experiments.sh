#!/usr/bin/env bash
# Reproduces the experiment tables of docs/experiments.md: the paper's three comparisons on the synthetic
# towns, every arm with the same budget (STEPS steps of batch 4, seed SEED) and the default
# model's recipe (SSIM + L1, min-reprojection, auto-mask, edge-aware smoothness 1e-3) with one
# factor changed:
#   base         wrap padding, 360°, edge-aware smoothness
#   nowrap       zero padding, no wrap anywhere (depth ablation)
#   secondorder  SfMLearner's second-order smoothness, weight 0.2
#   fov270/180/100   narrower crops of the same frames (pose vs field of view)
# then predicts the held-out town and evaluates depth (360° arms) and pose (all arms). Depth is
# the network alone (`--no-mirror`), as when the tables were made.
#
# Usage: scripts/experiments.sh [DATA [RUNS]]   (env: STEPS, default 2000; SEED, default 0;
# ARMS, default all, e.g. ARMS="base nowrap"; CYLSTEREO, the binary)
# DATA is made with `cylstereo synth --towns 4 --drives 5 --frames 400 --clearance 0 -o DATA`
# when missing (the dataset of docs/experiments.md's tables, made before traffic was kept out of the
# camera's way).
# Arms that finished (RUNS/<arm>/done) are skipped, so an interrupted run picks up again.
set -euo pipefail
DATA=${1:-data/towns}
RUNS=${2:-runs/experiments}
STEPS=${STEPS:-2000}
SEED=${SEED:-0}
ARMS=${ARMS:-base nowrap secondorder fov270 fov180 fov100}
CYL=${CYLSTEREO:-target/release/cylstereo}

[ -f "$DATA/dataset.json" ] || "$CYL" synth --towns 4 --drives 5 --frames 400 --clearance 0 -o "$DATA"
mkdir -p "$RUNS"
recipe=(--ssim --min-reprojection --auto-mask)
edge=(--smooth edge-aware --smooth-weight 0.001)

arm() {
  local name=$1; shift
  [[ " $ARMS " == *" $name "* ]] || return 0
  [ -f "$RUNS/$name/done" ] && return
  "$CYL" train --data "$DATA" -o "$RUNS/$name" --steps "$STEPS" --val-every 1000 \
    --checkpoint-every 500 --seed "$SEED" "${recipe[@]}" "$@" --force
  touch "$RUNS/$name/done"
}
arm base --size 256x64 "${edge[@]}"
arm nowrap --size 256x64 --no-wrap "${edge[@]}"
arm secondorder --size 256x64 --smooth second-order --smooth-weight 0.2
arm fov270 --size 256x64 --fov 270 "${edge[@]}"
arm fov180 --size 128x64 --fov 180 "${edge[@]}"
arm fov100 --size 128x64 --fov 100 "${edge[@]}"

for name in $ARMS; do
  pred="$RUNS/$name/pred"
  case $name in
    base|nowrap|secondorder)
      "$CYL" predict "$RUNS/$name" --data "$DATA" -o "$pred" --no-mirror --force
      echo "== depth: $name"
      "$CYL" eval depth --gt "$DATA/test" --pred "$pred/test" --within fov360 \
        --json "$RUNS/$name/depth.json" --force ;;
    *)
      "$CYL" predict "$RUNS/$name" --data "$DATA" -o "$pred" --poses-only --force ;;
  esac
  echo "== pose: $name"
  "$CYL" eval pose --gt "$DATA/test" --pred "$pred/test" --json "$RUNS/$name/pose.json" --force
done
