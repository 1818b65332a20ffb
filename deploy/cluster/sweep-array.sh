#!/usr/bin/env bash
# Written by `swarm cluster --shards 10 --image swarm:latest -- calibrate`.
# One array task per slice of the grid, all into out/shards; then the merge, which runs
# whatever the tasks did and names any shard that failed (afterok would leave it pending):
#   apptainer build swarm.sif docker-daemon://swarm:latest
#   mkdir -p out/shards && job=$(sbatch --parsable sweep-array.sh)
#   sbatch --dependency=afterany:$job sweep-merge.sh
#SBATCH --job-name=swarm-sweep
#SBATCH --array=0-9
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=02:00:00
#SBATCH --output=out/shards/%a.log
set -euo pipefail
mkdir -p out/shards
exec apptainer exec "${SWARM_SIF:-swarm.sif}" swarm calibrate --shard "$SLURM_ARRAY_TASK_ID/10" --out out/shards
