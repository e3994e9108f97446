"""Layer 4 of :mod:`pomsat.runners`: suites of questions, run and recorded.

:mod:`.suite` reads suite files, :mod:`.tasks` runs one task, :mod:`.records` writes and reads
the run records, :mod:`.bench` runs a suite on this machine, :mod:`.slurm` renders and reads SLURM
job arrays, :mod:`.instances` and :mod:`.calibrate` write instance families. Imports the solve,
solver and process layers.
"""
