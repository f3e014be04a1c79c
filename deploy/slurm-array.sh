#!/bin/bash
# cylstereo batch as a Slurm job array: task i of N renders the photos at list positions k with
# k mod N = i. cylstereo reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and
# SLURM_ARRAY_TASK_COUNT itself; keep the range contiguous (no `:step`).
# Submit: IN=/path/to/photos OUT=/path/to/stereo sbatch deploy/slurm-array.sh
#SBATCH --job-name=cylstereo
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --mem=6G
#SBATCH --time=04:00:00
#SBATCH --output=cylstereo-%A_%a.log
# On a GPU partition, add:  #SBATCH --gres=gpu:1
set -euo pipefail
: "${IN:?set IN to the photos (a folder, files or a .txt list)}"
: "${OUT:?set OUT to the output root}"
exec cylstereo batch "$IN" -o "$OUT"
