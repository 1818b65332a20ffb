#!/usr/bin/env bash
# Written by `swarm cluster --shards 10 --image swarm:latest -- calibrate`.
# Submit after sweep-array.sh: sbatch --dependency=afterany:$job sweep-merge.sh
#SBATCH --job-name=swarm-sweep-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=out/merge.log
set -euo pipefail
exec apptainer exec "${SWARM_SIF:-swarm.sif}" swarm calibrate --merge out/shards --out out/sweep
