"""CNF encodings of "a winning strategy of this class exists" (docs/encodings.md).

Every fact about an encoding lives in its :class:`EncodingSpec` in :data:`ENCODINGS`, and every
module reads it from there (the command line's ``--encoding`` choices, the suite checker, the k
schedule, the preprocessing switch, the incremental solver): ``paper`` (the baseline), ``layered``
(default), ``rank`` (size independent of k, always complete); ``traps`` is no CNF encoding but a
search over strategies with an incremental solver (``search``: ``pomsat solve`` runs it through
:mod:`pomsat.runners.solve.traps`; there is nothing to compile).

The table names each encoder's module and class instead of importing them, so that reading the
facts costs nothing (the encoders load numpy; ``pomsat --help`` and the belief-support path need
none of it): :meth:`EncodingSpec.load` imports the class when something is compiled.

Adding an encoding: write ``compiler/encodings/NAME.py`` with a subclass of
:class:`~pomsat.compiler.encodings.base.Encoding` (``name = "NAME"``, :meth:`emit`), add one
:class:`EncodingSpec` line to :data:`_SPECS`, and describe it in docs/encodings.md.

>>> [e.name for e in ENCODINGS.values()]
['layered', 'paper', 'rank', 'traps']
>>> ENCODINGS["rank"].needs_k, ENCODINGS["paper"].preprocess, ENCODINGS["layered"].grows_with_k
(False, False, True)
>>> sorted(NEEDS_K), sorted(NO_PREPROCESS), OBJECTIVE_ENCODINGS
(['layered', 'paper'], ['paper'], {'buchi': ('rank', 'layered'), 'cobuchi': ('rank',)})
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pomsat.compiler.errors import UsageError

if TYPE_CHECKING:
    from pomsat.compiler.encodings.base import Encoding
    from pomsat.compiler.model import Pomdp
    from pomsat.compiler.preprocess import Preprocessed
    from pomsat.compiler.strategy.classes import StrategyClass


@dataclass(frozen=True)
class EncodingSpec:
    """One encoding's facts: its name, where its encoder is, and how the search must treat it."""

    name: str
    #: ``module:Class`` of the encoder, imported by :meth:`load`
    encoder: str
    #: the CNF's size depends on the path-length bound k (the search deepens k; without it: one run)
    needs_k: bool
    #: compiled from the preprocessed model (False: the paper's baseline runs on the model as read)
    preprocess: bool = True
    #: :meth:`~pomsat.compiler.encodings.base.Encoding.emit_permanent` at k is a prefix of the same
    #: at any larger k (same clauses, order and ids): an incremental solver keeps those clauses
    #: from one k to the next; otherwise it gets a fresh solver per k
    grows_with_k: bool = False
    #: one line for ``--help`` and the docs
    summary: str = ""
    #: not a CNF encoding but a search engine (``traps``): ``encoder`` is its pure part, no CNF is compiled
    search: bool = False
    #: the infinite-play objectives it encodes beside reachability (docs/encodings.md "Objectives"):
    #: ``buchi`` (GF), ``cobuchi`` (FG)
    objectives: tuple[str, ...] = ()

    def load(self) -> type[Encoding]:
        """The encoder class (its module imported now)."""
        module, _, name = self.encoder.partition(":")
        return getattr(importlib.import_module(module), name)  # type: ignore[no-any-return]


_SPECS = (
    EncodingSpec("layered", "pomsat.compiler.encodings.layered:LayeredEncoding", needs_k=True, grows_with_k=True,
                 summary="witness edges with distance layers up to k (default)", objectives=("buchi",)),
    EncodingSpec("paper", "pomsat.compiler.encodings.paper:PaperEncoding", needs_k=True, preprocess=False,
                 summary="the paper's encoding, on the unpreprocessed model (the baseline)"),
    EncodingSpec("rank", "pomsat.compiler.encodings.rank:RankEncoding", needs_k=False,
                 summary="witness edges with a rank per pair: size independent of k, always complete",
                 objectives=("buchi", "cobuchi")),
    EncodingSpec("traps", "pomsat.compiler.traps:TrapProblem", needs_k=False, search=True,
                 summary="counterexample-guided search over strategies (no k, complete; pomsat solve only)"),
)

#: every encoding by name, in the order ``--encoding`` lists them
ENCODINGS: dict[str, EncodingSpec] = {spec.name: spec for spec in _SPECS}
#: encodings whose size depends on the path-length bound k (derived from :data:`ENCODINGS`)
NEEDS_K = frozenset(spec.name for spec in _SPECS if spec.needs_k)
#: encodings that run on the unpreprocessed model (derived from :data:`ENCODINGS`)
NO_PREPROCESS = frozenset(spec.name for spec in _SPECS if not spec.preprocess)
#: the encodings of each infinite-play objective, default first: one that needs no bound k
#: (derived from :data:`ENCODINGS`)
OBJECTIVE_ENCODINGS: dict[str, tuple[str, ...]] = {
    kind: tuple(s.name for s in sorted(_SPECS, key=lambda s: s.needs_k) if kind in s.objectives)
    for kind in ("buchi", "cobuchi")
}


def encoding_spec(name: str) -> EncodingSpec:
    """The named encoding's facts; an unknown name is a :class:`UsageError` listing the known ones."""
    try:
        return ENCODINGS[name]
    except KeyError:
        raise UsageError(f"unknown encoding {name!r} (expected one of: {', '.join(ENCODINGS)})") from None


def make_encoding(name: str, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                  symmetry: bool = True) -> Encoding:
    """The named encoder, set up for one instance (nothing is emitted yet); an objective it does
    not encode is a :class:`UsageError` naming the ones that do."""
    spec = encoding_spec(name)
    if spec.search:
        raise UsageError(f"{name} is a search over strategies, not a CNF encoding: nothing to compile "
                         f"(pomsat solve --encoding {name})")
    acc = pomdp.acceptance
    if acc is not None and acc.kind not in spec.objectives:
        raise UsageError(f"--encoding {name} does not encode {acc.label()} objectives (use "
                         + " or ".join(OBJECTIVE_ENCODINGS[acc.kind]) + ")")
    return spec.load()(pomdp, cls, pre, k, symmetry)


def __getattr__(name: str) -> Any:  # the encoders' shared types, loaded (with numpy) when asked for
    if name in ("Encoding", "EncodingInfo"):
        from pomsat.compiler.encodings import base  # noqa: PLC0415

        return getattr(base, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ENCODINGS", "NEEDS_K", "NO_PREPROCESS", "OBJECTIVE_ENCODINGS", "Encoding", "EncodingInfo", "EncodingSpec", "encoding_spec",
           "make_encoding"]
