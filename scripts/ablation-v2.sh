#!/usr/bin/env bash
# The depth model v2 ablation: on one version-2 dataset, every arm with the same budget (STEPS
# steps of batch 4, seed 0, augmentation on, from a random initialisation) and one factor
# changed from `gt256`:
#   none256     self-supervised only (the default model's objective: SSIM + L1,
#               min-reprojection, auto-mask, edge-aware smoothness 1e-3), 256×64
#   gt256       ground truth only (scale-invariant log loss), 256×64
#   both256     both objectives summed, 256×64
#   gtnowrap256 ground truth only with zero padding and no wrap (the paper's ablation), 256×64
#   gt512       ground truth only at the new size, 512×256
# then exports each arm's depth network and evaluates it with scripts/eval-kinds.sh (whole
# sphere, per kind, 0–45° and 45–75°).
#
# Usage: scripts/ablation-v2.sh DATA RUNS EVAL ASSETS   (env: STEPS, default 500; ARMS, default
# all; CYLSTEREO, the binary). DATA is the training set (see docs/depth-model.md), EVAL the
# folder of scripts/eval-kinds.sh. Finished arms (RUNS/<arm>/done) are skipped.
set -euo pipefail
DATA=${1:?usage: scripts/ablation-v2.sh DATA RUNS EVAL ASSETS}
RUNS=${2:?}
EVAL=${3:?}
ASSETS=${4-}
STEPS=${STEPS:-500}
ARMS=${ARMS:-gt256 none256 both256 gtnowrap256 gt512}
CYL=${CYLSTEREO:-cylstereo}
self=(--ssim --min-reprojection --auto-mask --smooth edge-aware --smooth-weight 0.001)
mkdir -p "$RUNS"
models=()
arm() {
  local name=$1; shift
  [[ " $ARMS " == *" $name "* ]] || return 0
  if [ ! -f "$RUNS/$name/done" ]; then
    "$CYL" train --data "$DATA" -o "$RUNS/$name" --steps "$STEPS" --batch 4 --seed 0 --augment \
      --val-every "$STEPS" --val-samples 64 --checkpoint-every 100 --force "$@" 2>/dev/null
    "$CYL" export-weights "$RUNS/$name" -o "$RUNS/$name.safetensors" --force \
      --note "ablation arm $name of scripts/ablation-v2.sh"
    touch "$RUNS/$name/done"
  fi
  models+=("$name=$RUNS/$name.safetensors")
}
arm gt256 --size 256x64 --supervision gt
arm none256 --size 256x64 "${self[@]}"
arm both256 --size 256x64 --supervision both "${self[@]}"
arm gtnowrap256 --size 256x64 --supervision gt --no-wrap
arm gt512 --size 512x256 --supervision gt
CYLSTEREO=$CYL "$(dirname "$0")/eval-kinds.sh" "$EVAL" "$ASSETS" "${models[@]}"
