"""YAML within bounds: a document whose aliases expand it far beyond its size is refused.

YAML aliases let a 600-byte file stand for 10^9 nodes ("billion laughs"). PyYAML composes such a
file cheaply (an alias is a second reference to one node), but anything that walks the result
(converting it, iterating a list of lists) does the 10^9 steps. :func:`check_expansion` counts
the nodes the document would have if every alias were written out — in time linear in the number
of *distinct* nodes, memoised — and refuses it when the count exceeds a budget proportional to the
file's size. Every YAML input pomsat reads (models, suites, strategy files, solver registries)
goes through it.
"""

from __future__ import annotations

from typing import Any

import yaml

from pomsat.compiler.errors import ModelError

#: expanded nodes allowed per character of the text, plus a floor (aliases for repeated rows stay fine)
NODES_PER_CHAR = 4
NODES_FLOOR = 100_000

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def expanded_nodes(node: yaml.Node | None, limit: int) -> int:
    """Nodes of the document with every alias written out, counted up to just beyond ``limit``.

    >>> text = "a: &a [x, x, x]\\nb: [*a, *a, *a]\\n"
    >>> expanded_nodes(yaml.compose(text), 10**6)
    20
    """
    memo: dict[int, int] = {}

    def size(n: yaml.Node, depth: int) -> int:
        key = id(n)
        if key in memo:
            return memo[key]
        if depth > 64:  # a recursive alias never ends: count it as too big
            return limit + 1
        total = 1
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                total += size(k, depth + 1) + size(v, depth + 1)
                if total > limit:
                    break
        elif isinstance(n, yaml.SequenceNode):
            for child in n.value:
                total += size(child, depth + 1)
                if total > limit:
                    break
        memo[key] = total
        return total

    return 0 if node is None else size(node, 0)


def check_expansion(node: yaml.Node | None, text: str, path: str | None) -> None:
    """Raise a :class:`ModelError` naming ``path`` if aliases blow the document up."""
    limit = NODES_FLOOR + NODES_PER_CHAR * len(text)
    if expanded_nodes(node, limit) > limit:
        raise ModelError(f"aliases expand the document to more than {limit} nodes from {len(text)} characters "
                         "(a 'billion laughs' file?); write the repeated parts out", path)


def safe_load(text: str, path: str | None) -> Any:
    """``yaml.safe_load`` of ``text``, refused if aliases blow it up (see :func:`check_expansion`).
    YAML errors propagate as :class:`yaml.YAMLError`."""
    check_expansion(yaml.compose(text, Loader=_Loader), text, path)
    return yaml.load(text, Loader=_Loader)
