"""The ``pomsat`` subcommands, one module each (``solve`` -> :mod:`pomsat.runners.cli.commands.solve`).

:data:`COMMANDS` holds each command's one-line summary, here and not in its module, so that
``pomsat --help`` and ``pomsat --version`` list the commands without importing any of them: a
command's module imports what its work needs (numpy, the solver registry, the schedule), and
only the command that runs should pay for that.
"""

#: command name -> its summary in ``pomsat --help`` (the order of that listing); the module of
#: a command is its name with ``-`` as ``_``, and its ``register`` takes its summary from here
COMMANDS: dict[str, str] = {
    "solve": "find a verified winning strategy, or prove none of that size exists",
    "explicit": "decide almost-sure reachability for general strategies (belief-support algorithm)",
    "compile": "write the CNF (and symbol map) for one class and k",
    "run": "run one SAT solver on a CNF under limits and print the record",
    "decode": "turn a solver's model into a strategy and verify it",
    "verify": "check that a strategy file wins almost surely on a model",
    "generate": "write a benchmark family instance (escape:5, rocksample:RS4, hallway:HW3) to a file",
    "solvers": "list the solver registry: found or not, path, version",
    "bench": "run a suite in a local process pool (resumes: skips tasks with a record)",
    "report": "render tables (Markdown, LaTeX), a CSV and plots from run records",
    "array": "run a suite as SLURM job arrays (or resubmit a run folder's missing tasks)",
    "task": "run one task of a run folder (what each SLURM array element runs)",
    "collect": "report a SLURM run's progress and merge its records into results/",
    "instances": "write a suite's instances as xz DIMACS with a CSV and a description",
    "check-proof": "re-check a DRAT proof of a CNF with the independent checker",
    "generate-cnf": "write a family instance's CNF, deterministically (competition generator)",
}
