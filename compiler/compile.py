"""Model + class + encoding + k → a DIMACS file and its symbol map, streamed.

The encoder runs twice: once into a counter (for the exact header), once into the writer.
Provenance (cnfgen style) goes into the header comments.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from pomsat.compiler import __version__
from pomsat.compiler.dimacs import ClauseCounter, DimacsWriter
from pomsat.compiler.encodings import NO_PREPROCESS, EncodingInfo, make_encoding
from pomsat.compiler.model import Pomdp
from pomsat.compiler.preprocess import Preprocessed, preprocess
from pomsat.compiler.strategy import StrategyClass
from pomsat.compiler.text import token
from pomsat.compiler.symbols import SymbolMap, build_map, map_path_for, write_map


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
) -> Compiled:
    started = time.perf_counter()
    out = Path(out)
    if pre is None:
        pre = preprocess_for(pomdp, encoding, preprocess_enabled)
    enc = make_encoding(encoding, pomdp, cls, pre, k, symmetry)
    counter = ClauseCounter()
    enc.emit(counter)
    info = enc.info()
    comments = [
        f"pomsat {__version__}: almost-sure reachability with a small strategy",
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
    writer = DimacsWriter(out, info.num_vars, counter.clauses, comments)
    try:
        enc.emit(writer)
        digest = writer.close()
    except BaseException:
        writer.abort()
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
