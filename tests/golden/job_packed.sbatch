#!/bin/bash
# pomsat array job 2 of run /scratch/pomsat runs/paper m1
# runs the manifest lines listed below for SLURM_ARRAY_TASK_ID, one after another; rendered by `pomsat array`.
#SBATCH --job-name=pomsat-paper
#SBATCH --array=0-3%4
#SBATCH --time=0-00:09:00
#SBATCH --mem=3072M
#SBATCH --cpus-per-task=1
#SBATCH --output='/scratch/pomsat runs/paper m1/logs/%A_%a.out'
#SBATCH --error='/scratch/pomsat runs/paper m1/logs/%A_%a.err'
#SBATCH --partition=short
#SBATCH --account=proj-42
#SBATCH --qos=long
#SBATCH --exclusive
#SBATCH --comment='two words #not a comment'
set -u
elements=(
  0-2 3-5 6-7,9 10
)
exec '/opt/py env/bin/python3' -P -m pomsat task '/scratch/pomsat runs/paper m1' "${elements[$SLURM_ARRAY_TASK_ID]}"
