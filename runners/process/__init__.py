"""Layer 1 of :mod:`pomsat.runners`: processes and their limits.

The executor (:mod:`.executor`) is the one place that starts a solver's process; it hands the
process to a per-run supervisor (:mod:`.supervisor`) that owns its time, memory and output limits
and kills its whole tree. Python work that must run under the same limits goes through
:mod:`.child` (a child interpreter), :mod:`.forked` (a forked child) or :mod:`.inprocess`;
:mod:`.pool` is the worker pool of ``pomsat bench``. Nothing here knows about solvers, encodings or
suites: this layer imports only :mod:`pomsat.compiler`.
"""
