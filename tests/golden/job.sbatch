#!/bin/bash
# pomsat array job 1 of run /scratch/pomsat runs/paper m1
# runs manifest line 1001 + SLURM_ARRAY_TASK_ID; rendered by `pomsat array`.
#SBATCH --job-name=pomsat-paper
#SBATCH --array=0-19%2
#SBATCH --time=0-00:07:00
#SBATCH --mem=3072M
#SBATCH --cpus-per-task=1
#SBATCH --output='/scratch/pomsat runs/paper m1/logs/%A_%a.out'
#SBATCH --error='/scratch/pomsat runs/paper m1/logs/%A_%a.err'
#SBATCH --partition=short
#SBATCH --account=proj-42
set -u
exec '/opt/py env/bin/python3' -P -m pomsat task '/scratch/pomsat runs/paper m1' "$((SLURM_ARRAY_TASK_ID + 1001))"
