"""SLURM job arrays: :mod:`.render` writes sbatch scripts (pure), :mod:`.io` submits and reads them."""
