"""Layer 5 of :mod:`pomsat.runners`: what people read and look at.

:mod:`.summary` computes tables from run records, :mod:`.render` writes them (Markdown, LaTeX,
CSV), :mod:`.paper` and :mod:`.speed` are the paper and speed layouts, :mod:`.plots` the cactus
and scatter plots, :mod:`.draw` the pictures of strategies. Imports the layers below.
"""
