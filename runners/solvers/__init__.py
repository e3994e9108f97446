"""Layer 2 of :mod:`pomsat.runners`: SAT solvers as registry entries.

:mod:`.registry` reads ``solvers.yaml`` (a new solver is a YAML entry, never new code),
:mod:`.conventions` the output conventions (``s``/``v`` lines, model files), :mod:`.run` runs one
solver on one CNF through the executor, :mod:`.proof_check` checks DRAT proofs and
:mod:`.pysat_solve` is the child program behind the ``pysat-*`` entries. Imports the process layer.
"""
