"""A strategy as a picture's data: the controller graph (and its DOT text), from what is reachable.

``pomsat solve … --draw FILE`` shows the finite-state controller a solver found: one node per
memory state, listing the observations met there with the actions played on them, and one edge
per memory update, labelled with the (observation, action) pairs that take it. Only what the
strategy can actually meet is drawn (the (state, memory) pairs reachable in the product chain),
so a picture of a large model stays about the controller, not about keys nobody visits.

This module is pure: it builds :class:`ControllerGraph` and writes DOT text
(:func:`controller_dot`); rendering it (graphviz's ``dot`` or matplotlib) is
:mod:`pomsat.runners.report.draw`'s job. Names are the model's own; they pass through
:func:`pomsat.compiler.text.one_line` and DOT string escaping, so no name can end a DOT line or a label.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy
from pomsat.compiler.text import one_line

#: at most this many "observation / action" lines on one edge label (the rest are counted)
EDGE_LINES = 6
#: at most this many "observation → actions" lines in one node (the rest are counted)
NODE_LINES = 24
#: what the edge labels mean (an update is keyed by the action played and the observation after it)
EDGE_LEGEND = "nodes: observation \u2192 actions played; edges: observation seen next / action played"
#: the table row of the paper's controller (its actions depend on the memory state alone)
ANY_OBSERVATION = "(any observation)"


def reachable_pairs(pomdp: Pomdp, strategy: Strategy) -> list[tuple[int, int]]:
    """The (state, memory) pairs reachable under ``strategy``, in breadth-first order.

    Target and avoid states are included but not expanded (they end a run).
    """
    start = [(s, strategy.initial_memory) for s in pomdp.initial_support()]
    seen = set(start)
    order: deque[tuple[int, int]] = deque(start)
    out: list[tuple[int, int]] = []
    while order:
        s, m = order.popleft()
        out.append((s, m))
        if s in pomdp.targets or s in pomdp.avoid:
            continue
        row = pomdp.trans[s]
        for a in strategy.act(m, pomdp.obs[s]):
            for t, _ in row.get(a, ()):
                for m2 in strategy.next_memory(m, pomdp.obs[t], a):
                    if (t, m2) not in seen:
                        seen.add((t, m2))
                        order.append((t, m2))
    return out


@dataclass
class ControllerGraph:
    """Memory states with their observation → actions table, and the updates between them."""

    memory: int
    initial: int
    #: memory -> [(observation name, [action names])], in observation order
    tables: dict[int, list[tuple[str, list[str]]]] = field(default_factory=dict)
    #: (from memory, to memory) -> [(observation name, action name)] that take this update
    edges: dict[tuple[int, int], list[tuple[str, str]]] = field(default_factory=dict)
    title: str = ""
    #: memory states of some reachable pair (target and avoid states included)
    reached: set[int] = field(default_factory=set)

    @staticmethod
    def name(m: int) -> str:
        return Strategy.memory_name(m)


def controller_graph(pomdp: Pomdp, strategy: Strategy) -> ControllerGraph:
    """The controller of ``strategy`` restricted to the keys met on reachable pairs.

    >>> from pomsat.compiler.formats.native import from_dict
    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> p = from_dict({"states": ["s", "g"], "actions": ["go"], "initial": "s", "targets": ["g"],
    ...                "observations": {"s": "o", "g": "goal"},
    ...                "transitions": {"s": {"go": {"g": 1}}}})
    >>> g = controller_graph(p, Strategy(StrategyClass(), {(0, p.obs[0]): frozenset({0})}))
    >>> g.tables[0], g.edges
    ([('o', ['go'])], {(0, 0): [('goal', 'go')]})
    """
    an, zn = pomdp.action_names, pomdp.obs_names
    met: dict[int, set[int]] = {m: set() for m in range(strategy.memory)}
    updates: dict[tuple[int, int], set[tuple[int, int]]] = {}
    reached: set[int] = set()
    for s, m in reachable_pairs(pomdp, strategy):
        reached.add(m)
        if s in pomdp.targets or s in pomdp.avoid:
            continue
        z = pomdp.obs[s]
        met[m].add(z)
        row = pomdp.trans[s]
        for a in strategy.act(m, z):
            for t, _ in row.get(a, ()):
                for m2 in strategy.next_memory(m, pomdp.obs[t], a):
                    updates.setdefault((m, m2), set()).add((pomdp.obs[t], a))
    graph = ControllerGraph(strategy.memory, strategy.initial_memory,
                            title=f"{pomdp.name}: {strategy.cls.label()}", reached=reached)
    for m in range(strategy.memory):
        graph.tables[m] = [(zn[z], sorted(an[a] for a in strategy.act(m, z)))
                           for z in sorted(met[m])]
        if strategy.cls.paper_controller and graph.tables[m]:
            # the paper's controller plays one action set per memory state, whatever it sees
            graph.tables[m] = [(ANY_OBSERVATION, graph.tables[m][0][1])]
    for key in sorted(updates):
        graph.edges[key] = [(zn[z], an[a]) for z, a in sorted(updates[key])]
    return graph


def node_lines(graph: ControllerGraph, m: int) -> list[str]:
    """The text of memory state ``m``'s node: its name, then ``observation → actions`` lines."""
    rows = graph.tables.get(m, [])
    lines = [f"{one_line(z)} \u2192 {', '.join(one_line(a) for a in acts)}"
             for z, acts in rows[:NODE_LINES]]
    if len(rows) > NODE_LINES:
        lines.append(f"(+{len(rows) - NODE_LINES} more observations)")
    return [graph.name(m) + (" (initial)" if m == graph.initial else "")] + \
        (lines or ["(only in target or avoid states)" if m in graph.reached
                   else "(never reached)"])


def edge_lines(graph: ControllerGraph, key: tuple[int, int]) -> list[str]:
    """The label of one update edge: ``observation / actions`` lines, cut after EDGE_LINES.

    >>> g = ControllerGraph(2, 0, edges={(0, 1): [("o1", "a"), ("o1", "b"), ("o2", "a")]})
    >>> edge_lines(g, (0, 1))
    ['o1 / a, b', 'o2 / a']
    """
    by_obs: dict[str, list[str]] = {}
    for z, a in graph.edges[key]:
        by_obs.setdefault(z, []).append(a)
    rows = list(by_obs.items())
    lines = [f"{one_line(z)} / {', '.join(one_line(a) for a in acts)}"
             for z, acts in rows[:EDGE_LINES]]
    if len(rows) > EDGE_LINES:
        lines.append(f"(+{len(rows) - EDGE_LINES} more observations)")
    return lines


def dot_string(text: str) -> str:
    """``text`` as a DOT double-quoted string (one line; quotes and backslashes escaped).

    >>> dot_string('a "b" \\\\ c\\nd')
    '"a \\\\"b\\\\" \\\\\\\\ c\\\\\\\\nd"'
    """
    return '"' + one_line(text).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _label(lines: list[str]) -> str:
    """A DOT label of left-justified lines (``\\l`` ends each; the text itself is escaped)."""
    return '"' + "".join(dot_string(line)[1:-1] + "\\l" for line in lines) + '"'


def controller_dot(graph: ControllerGraph) -> str:
    """The controller as a graphviz DOT digraph (memory states as boxes, updates as edges).

    Self-updates are drawn as loops; a memoryless strategy is one node without edges.
    """
    out = ["digraph controller {", f"  label={_label([graph.title, EDGE_LEGEND])};", "  labelloc=t;",
           "  rankdir=LR;", '  node [shape=box, style=rounded, fontname="Helvetica"];',
           '  edge [fontname="Helvetica", fontsize=10];',
           '  start [shape=point, width=0.12, label=""];']
    for m in range(graph.memory):
        out.append(f"  {graph.name(m)} [label={_label(node_lines(graph, m))}];")
    out.append(f"  start -> {graph.name(graph.initial)};")
    if graph.memory > 1:
        for key in graph.edges:
            out.append(f"  {graph.name(key[0])} -> {graph.name(key[1])} "
                       f"[label={_label(edge_lines(graph, key))}];")
    out.append("}")
    return "\n".join(out) + "\n"
