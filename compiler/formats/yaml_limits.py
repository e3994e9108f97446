"""YAML within bounds: a document whose aliases expand it far beyond its size is refused.

YAML aliases let a 600-byte file stand for 10^9 nodes ("billion laughs"). PyYAML composes such a
file cheaply (an alias is a second reference to one node), but anything that walks the result
(converting it, iterating a list of lists) does the 10^9 steps. :func:`check_expansion` counts
the nodes the document would have if every alias were written out — in time linear in the number
of *distinct* nodes, memoised — and refuses it when the count exceeds a budget proportional to the
file's size. Every YAML input pomsat reads (models, suites, strategy files, solver registries)
goes through it.

Nesting is bounded too (:func:`check_depth`): the C loader composes recursively in C, so a
200-byte file of 100,000 ``[`` crashes the interpreter (a segmentation fault, not even an
exception), and the pure-Python one raises ``RecursionError``. A document nesting deeper than
:data:`MAX_NESTING` levels is refused before it is composed.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from pomsat.compiler.errors import ModelError

#: expanded nodes allowed per character of the text, plus a floor (aliases for repeated rows stay fine)
NODES_PER_CHAR = 4
NODES_FLOOR = 100_000

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

#: the deepest nesting of collections accepted (a model nests 4 deep, a suite or strategy file a few more)
MAX_NESTING = 200

_BLOCK_LEAD = re.compile(r"^[ \t]*(?:[-?][ \t]+)*", re.MULTILINE)
_OPEN = (yaml.SequenceStartEvent, yaml.MappingStartEvent)
_CLOSE = (yaml.SequenceEndEvent, yaml.MappingEndEvent)


def _surely_shallow(text: str, limit: int) -> bool:
    """A quick, sound test that ``text`` nests at most ``limit`` deep: few enough ``[``/``{`` in
    all (each flow level needs one; a count, because a bracket inside a quoted name cannot be told
    from a real one without parsing) and no line that starts far to the right or with a long run of
    ``- `` (block levels: each needs a column or an indicator more)."""
    flow = text.count("[") + text.count("{")
    if flow > limit:
        return False
    lead = max(map(len, _BLOCK_LEAD.findall(text)), default=0)
    return flow + 2 * lead + 2 <= limit


def nesting_depth(text: str, limit: int) -> int:
    """How deep ``text``'s collections nest, counted up to just beyond ``limit`` (YAML parser events:
    no recursion, and the count stops there, so a deep file costs no more than ``limit`` levels).

    >>> nesting_depth("a: [[1], {b: [2]}]", 100), nesting_depth("[" * 10**5, 100)
    (4, 101)
    """
    depth = deepest = 0
    try:
        for event in yaml.parse(text, Loader=_Loader):
            if isinstance(event, _OPEN):
                depth += 1
                if depth > deepest:
                    deepest = depth
                    if deepest > limit:
                        break
            elif isinstance(event, _CLOSE):
                depth -= 1
    except yaml.YAMLError as exc:
        if "nesting depth" in str(exc):  # PyYAML >= 6.0.5 (libyaml's own bound, 1000 levels) stops first
            return limit + 1
        # otherwise the loader reports the syntax error itself
    return deepest


def check_depth(text: str, path: str | None, limit: int = MAX_NESTING) -> None:
    """Raise a :class:`ModelError` naming ``path`` if the document nests deeper than ``limit``
    (before the loader recurses into it)."""
    if not _surely_shallow(text, limit) and nesting_depth(text, limit) > limit:
        raise ModelError(f"the document nests deeper than {limit} levels (lists or mappings within each "
                         "other); nothing pomsat reads nests that deep", path)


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
    check_depth(text, path)
    check_expansion(yaml.compose(text, Loader=_Loader), text, path)
    return yaml.load(text, Loader=_Loader)
