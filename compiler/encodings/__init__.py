"""CNF encodings of "a winning strategy of this class exists" (docs/encodings.md).

``make_encoding(name, ...)`` picks one by name: ``paper`` (the baseline), ``layered``
(default), ``rank`` (size independent of k, always complete).
"""

from __future__ import annotations

from pomsat.compiler.encodings.base import Encoding, EncodingInfo
from pomsat.compiler.encodings.layered import LayeredEncoding
from pomsat.compiler.encodings.paper import PaperEncoding
from pomsat.compiler.encodings.rank import RankEncoding
from pomsat.compiler.errors import UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed
from pomsat.compiler.strategy.classes import StrategyClass

ENCODINGS: dict[str, type[Encoding]] = {
    "layered": LayeredEncoding,
    "paper": PaperEncoding,
    "rank": RankEncoding,
}

#: encodings whose size depends on the path-length bound k
NEEDS_K = frozenset({"layered", "paper"})
#: encodings that run on the unpreprocessed model
NO_PREPROCESS = frozenset({"paper"})


def make_encoding(name: str, pomdp: Pomdp, cls: StrategyClass, pre: Preprocessed, k: int | None,
                  symmetry: bool = True) -> Encoding:
    try:
        enc = ENCODINGS[name]
    except KeyError:
        raise UsageError(f"unknown encoding {name!r} (expected one of: {', '.join(ENCODINGS)})") from None
    return enc(pomdp, cls, pre, k, symmetry)


__all__ = ["ENCODINGS", "NEEDS_K", "NO_PREPROCESS", "Encoding", "EncodingInfo", "make_encoding"]
