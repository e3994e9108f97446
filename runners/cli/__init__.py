"""Layer 6 of :mod:`pomsat.runners`: the command line.

:mod:`.main` dispatches ``pomsat COMMAND`` to :mod:`.commands`, :mod:`.options` holds the options
several commands share, :mod:`.exit_codes` the exit codes. Nothing below this layer imports it.
"""
