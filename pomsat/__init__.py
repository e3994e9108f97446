"""pomsat: almost-sure reachability in POMDPs with small strategies, by compilation to SAT.

The public API lives here; the pure half is :mod:`pomsat.compiler` (parse, encode, stream, decode,
verify — it never starts a process) and the impure half :mod:`pomsat.runners` (solvers, limits,
files, clusters, the command line).
"""

from pomsat.compiler import __version__
from pomsat.compiler.load import load_model
from pomsat.compiler.verify import verify

__all__ = ["__version__", "load_model", "verify"]
