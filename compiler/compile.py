"""Model + class + encoding + k → a DIMACS file and its symbol map, streamed.

The encoder runs twice: once into a counter (for the exact header), once into the writer; a small
instance (its literals within :data:`REPLAY_BYTES`) is kept by the counter and written from
there instead of being encoded again. Provenance (cnfgen style) goes into the header comments.
``stop`` (a callable the caller owns: a deadline, a cancelled attempt) is asked as the clauses
stream; when it says True the compile raises :class:`~pomsat.compiler.errors.Stopped` and leaves
no partial CNF behind.

With a ``feed`` (:class:`LayerFeed`: an incremental solver's input) the second run goes to the
writer and to the feed alike, so the file is exactly what the solver was given, in the order an
incremental solver needs: the clauses a larger k keeps, ``feed.begin_final()``, then the ones it
replaces (:meth:`~pomsat.compiler.encodings.base.Encoding.emit_permanent`, ``emit_final``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol, Sequence

import numpy as np

from pomsat.compiler import __version__
from pomsat.compiler.dimacs import ClauseCounter, DimacsWriter
from pomsat.compiler.errors import Stopped
from pomsat.compiler.encodings import NO_PREPROCESS, make_encoding
from pomsat.compiler.encodings.base import EncodingInfo
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed, preprocess
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.text import token
from pomsat.compiler.symbols import SymbolMap, build_map, map_path_for, write_map

#: an instance whose literals take at most this many bytes (8 per literal) is encoded once
REPLAY_BYTES = 64 << 20


@dataclass
class Compiled:
    cnf_path: Path
    map_path: Path
    num_vars: int
    num_clauses: int
    gbd_hash: str
    info: EncodingInfo
    symmap: SymbolMap
    compile_s: float
    clauses_by_family: dict[str, int] = field(default_factory=dict)
    variables_by_family: dict[str, int] = field(default_factory=dict)


class LayerFeed(Protocol):
    """A second sink beside the DIMACS writer: told where the k-dependent clauses begin."""

    label: str

    def block(self, lits: np.ndarray) -> None:
        """Add equal-width clauses."""

    def clause(self, lits: Sequence[int]) -> None:
        """Add one clause."""

    def begin_final(self) -> None:
        """The clauses from here on are replaced at a larger k (the rest are kept)."""


class _Tee:
    """Every clause to the writer and to the feed, with the writer's label."""

    def __init__(self, writer: DimacsWriter, feed: LayerFeed) -> None:
        self.writer, self.feed = writer, feed

    @property
    def label(self) -> str:
        return self.writer.label

    @label.setter
    def label(self, value: str) -> None:
        self.writer.label = self.feed.label = value

    def block(self, lits: np.ndarray) -> None:
        self.writer.block(lits)
        self.feed.block(lits)

    def clause(self, lits: Sequence[int]) -> None:
        self.writer.clause(lits)
        self.feed.clause(lits)


def preprocess_for(pomdp: Pomdp, encoding: str, enabled: bool) -> Preprocessed:
    return preprocess(pomdp, enabled=enabled and encoding not in NO_PREPROCESS)


def compile_to_file(
    pomdp: Pomdp,
    cls: StrategyClass,
    encoding: str,
    k: int | None,
    out: Path,
    pre: Preprocessed | None = None,
    preprocess_enabled: bool = True,
    symmetry: bool = True,
    command_line: Sequence[str] = (),
    feed: LayerFeed | None = None,
    stop: Callable[[], bool] | None = None,
) -> Compiled:
    """Compile into ``out`` (and its symbol map); with ``feed``, give the same clauses to it."""
    started = time.perf_counter()
    out = Path(out)
    if pre is None:
        pre = preprocess_for(pomdp, encoding, preprocess_enabled)
    enc = make_encoding(encoding, pomdp, cls, pre, k, symmetry)
    counter = ClauseCounter(stop, keep_bytes=REPLAY_BYTES if feed is None else 0)
    enc.emit(counter)
    info = enc.info()
    comments = [
        f"pomsat {__version__}: almost-sure reachability with a small strategy" if pomdp.acceptance is None else
        f"pomsat {__version__}: almost-sure {pomdp.acceptance.label()} ({pomdp.acceptance.kind}) with a small strategy",
        f"model {token(pomdp.name)} fingerprint {pomdp.fingerprint()} states {pomdp.num_states} "
        f"actions {pomdp.num_actions} observations {pomdp.num_obs}",
        f"class {cls.label()} ({', '.join(f'{k_}={v}' for k_, v in cls.as_dict().items())})",
        f"encoding {encoding} k {k if k is not None else '-'} complete {str(info.complete).lower()} "
        f"preprocess {str(pre.enabled).lower()} symmetry {str(symmetry).lower()}",
    ]
    if command_line:
        comments.append("command " + " ".join(token(a) for a in command_line))
    comments.append(f"symbols {token(map_path_for(out).name)}")
    # V is the largest variable that occurs (ids a family reserved but no clause uses are left
    # out of the count, so solvers see no header mismatch); the map keeps the families' ranges
    info.num_vars = counter.max_var
    writer = DimacsWriter(out, info.num_vars, counter.clauses, comments, stop=stop)
    try:
        if feed is None and counter.kept is not None:
            counter.replay(writer)
            counter.kept = None
        elif feed is None:
            enc.emit(writer)
        else:
            tee = _Tee(writer, feed)
            enc.emit_permanent(tee)
            feed.begin_final()
            enc.emit_final(tee)
        digest = writer.close()
    except BaseException as exc:
        writer.abort()
        if isinstance(exc, Stopped):
            out.unlink(missing_ok=True)  # half a CNF is no instance
        raise
    symmap = build_map(pomdp, info, counter.clauses, digest)
    map_path = map_path_for(out)
    write_map(map_path, symmap)
    return Compiled(
        cnf_path=out,
        map_path=map_path,
        num_vars=info.num_vars,
        num_clauses=counter.clauses,
        gbd_hash=digest,
        info=info,
        symmap=symmap,
        compile_s=time.perf_counter() - started,
        clauses_by_family=dict(counter.by_label),
        variables_by_family={f.name: f.size for f in info.families},
    )
