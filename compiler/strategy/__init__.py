"""Strategies: their classes (:mod:`.classes`), files (:mod:`.files`), the independent verifier
(:mod:`.verify`), shrinking (:mod:`.shrink`), embedding a smaller class in a larger one
(:mod:`.embed`), the chain a strategy induces (:mod:`.chain`) and the data behind drawings
(:mod:`.graph`, :mod:`.gridview`)."""
