"""Layer 3 of :mod:`pomsat.runners`: answering a question about a model.

One attempt (:mod:`.attempt`: compile, solve, decode, verify) is the unit; :mod:`.search` runs the
attempts of a strategy class (with :mod:`.race`, :mod:`.portfolio`, :mod:`.incremental` and the
memoryless :mod:`.prepass`), :mod:`.auto` is the default schedule over memory sizes beside the
belief-support algorithm (:mod:`.explicit`, run in a child). Imports the solver and process layers.
"""
