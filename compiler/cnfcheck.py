"""Reads DIMACS CNF files as a stream and checks them: models against clauses, files against the rules.

A SAT answer is only trusted once its model satisfies every clause of the file the solver read, and
a compiled file is only handed to solvers if it follows the SAT competition's DIMACS rules exactly.
Files have millions of clauses, so nothing here loads a whole file: it reads big chunks cut at line
ends, splits them with ``bytes.split`` and converts with ``int``; the per-literal work runs inside
C-level ``map``/``bytes``/``re`` calls rather than Python loops.

Two readers with different strictness:

* lenient (:func:`iter_clauses`, :func:`read_header`, :func:`check_model`): comment lines anywhere,
  any whitespace, a clause may span lines, an old-style ``%`` end marker stops the body;
* strict (:func:`strict_check`): comments only before the header, exactly ``p cnf V C``, one clause
  per line written as single-space-separated literals in ``-V..V`` (no ``-0``, no leading zeros)
  ending in ``0``, no empty or blank line, no trailing garbage, exactly ``C`` clauses.
  Errors are :class:`ValueError` with ``path:line:`` in front.

Supported compressions by suffix: ``.gz``, ``.xz`` (and ``.lzma``), ``.bz2``.
"""

from __future__ import annotations

import bz2
import gzip
import io
import lzma
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO, Callable, Iterable, Iterator

import numpy as np

from pomsat.compiler.errors import Stopped

#: bytes read per chunk (cut back to the last line end)
CHUNK = 1 << 22

_HEADER_STRICT = re.compile(rb"p cnf (0|[1-9][0-9]*) (0|[1-9][0-9]*)\n")
_LINE_STRICT = re.compile(rb"(?:-?[1-9][0-9]* )*0")
_TOKEN_STRICT = re.compile(rb"-?[1-9][0-9]*|0")


def open_cnf(path: str | Path) -> BinaryIO:
    """Open a CNF file for binary reading, decompressing by suffix."""
    name = str(path)
    if name.endswith(".gz"):
        return gzip.open(name, "rb")  # type: ignore[return-value]
    if name.endswith((".xz", ".lzma")):
        return lzma.open(name, "rb")  # type: ignore[return-value]
    if name.endswith(".bz2"):
        return bz2.open(name, "rb")  # type: ignore[return-value]
    return open(name, "rb")


def _line_chunks(f: BinaryIO, first: bytes = b"") -> Iterator[bytes]:
    """Chunks of the rest of ``f`` that end at a line end (the last one may not)."""
    rest = first
    while True:
        data = f.read(CHUNK)
        if not data:
            if rest:
                yield rest
            return
        data = rest + data
        cut = data.rfind(b"\n")
        if cut < 0:
            rest = data
            continue
        rest = data[cut + 1:]
        yield data[: cut + 1]


def _lenient_header(f: BinaryIO, path: str | Path) -> tuple[int, int, int]:
    """Read comments and the ``p cnf`` line; return (nvars, nclauses, lines read)."""
    lineno = 0
    for raw in f:
        lineno += 1
        line = raw.strip()
        if not line or line.startswith(b"c"):
            continue
        parts = line.split()
        if len(parts) == 4 and parts[0] == b"p" and parts[1] == b"cnf":
            try:
                nvars, nclauses = int(parts[2]), int(parts[3])
            except ValueError:
                break
            if nvars < 0 or nclauses < 0:
                break
            return nvars, nclauses, lineno
        break
    raise ValueError(f"{path}:{lineno}: missing or malformed 'p cnf VARIABLES CLAUSES' header")


def read_header(path: str | Path) -> tuple[int, int]:
    """The (variables, clauses) of the file's ``p cnf`` header; reads nothing past it."""
    with open_cnf(path) as f:
        nvars, nclauses, _ = _lenient_header(f, path)
    return nvars, nclauses


def _int_chunks(f: BinaryIO, path: str | Path) -> Iterator[list[int]]:
    """The body's literals and clause-ending zeros as lists of ints, one list per chunk."""
    for chunk in _line_chunks(f):
        stop = False
        if b"c" in chunk or b"%" in chunk:
            kept = []
            for line in chunk.split(b"\n"):
                s = line.lstrip()
                if s.startswith(b"%"):
                    stop = True
                    break
                if not s.startswith(b"c"):
                    kept.append(line)
            chunk = b"\n".join(kept)
        try:
            ints = list(map(int, chunk.split()))
        except ValueError as exc:
            raise ValueError(f"{path}: not a literal in the clauses: {exc}") from None
        yield ints
        if stop:
            return


def iter_clauses(path: str | Path) -> Iterator[list[int]]:
    """Yield every clause of the file as a list of nonzero literals (lenient reader).

    A last clause missing its terminating ``0`` is still yielded.
    """
    with open_cnf(path) as f:
        _lenient_header(f, path)
        carry: list[int] = []
        for ints in _int_chunks(f, path):
            start = 0
            try:
                while True:
                    end = ints.index(0, start)
                    if carry:
                        yield carry + ints[start:end]
                        carry = []
                    else:
                        yield ints[start:end]
                    start = end + 1
            except ValueError:
                carry.extend(ints[start:])
        if carry:
            yield carry


@dataclass(frozen=True)
class ModelCheck:
    """What checking an assignment against a CNF found.

    ``falsified``: 0-based index (file order) of the first clause with no true literal, or None.
    ``clause``: that clause's literals. ``incomplete``: that clause has a variable the assignment
    leaves unassigned. ``contradiction``: a variable the assignment sets both ways, or None.
    """

    nvars: int
    nclauses: int
    falsified: int | None = None
    clause: tuple[int, ...] | None = None
    incomplete: bool = False
    contradiction: int | None = None

    @property
    def ok(self) -> bool:
        return self.falsified is None and self.contradiction is None

    def describe(self) -> str:
        if self.contradiction is not None:
            return f"model sets variable {self.contradiction} both true and false"
        if self.falsified is None:
            return "model satisfies every clause"
        lits = " ".join(map(str, self.clause or ()))
        what = "incomplete model leaves unsatisfied" if self.incomplete else "model falsifies"
        return f"{what} clause {self.falsified + 1} of {self.nclauses}: {lits} 0"


def _array_chunks(f: BinaryIO, path: str | Path) -> Iterator[np.ndarray]:
    """Like :func:`_int_chunks`, as numpy arrays parsed at C speed (the model check reads
    multi-million-clause files); a chunk numpy cannot parse whole goes the exact way, which
    raises the precise error."""
    for chunk in _line_chunks(f):
        if b"c" in chunk or b"%" in chunk:
            for ints in _int_chunks(io.BytesIO(chunk), path):
                yield np.array(ints, dtype=np.int64)
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                arr = np.fromstring(chunk, dtype=np.int64, sep=" ")
            except (DeprecationWarning, ValueError):
                arr = None
        if arr is None or (chunk.strip() and arr.size == 0):
            yield np.array(next(_int_chunks(io.BytesIO(chunk), path), []), dtype=np.int64)
        else:
            yield arr


def check_model_detail(path: str | Path, assignment: Iterable[int],
                       stop: Callable[[], bool] | None = None) -> ModelCheck:
    """Check ``assignment`` (literals; a variable not in it makes both its literals false).

    ``stop``: asked between chunks of clauses; when it says so, :class:`Stopped` is raised (the
    caller's deadline passed: the paper encoding's HW9 CNF has tens of millions of clauses).
    """
    with open_cnf(path) as f:
        nvars, nclauses, _ = _lenient_header(f, path)
        given = assignment if isinstance(assignment, np.ndarray) else list(assignment)
        try:  # numpy, not a Python loop: a model has millions of literals
            arr = np.asarray(given, dtype=np.int64).reshape(-1)
            far = np.flatnonzero((arr < -nvars) | (arr > nvars))
            beyond = int(arr[far[0]]) if far.size else None
        except OverflowError:  # a literal beyond any header's variables
            beyond = next(x for x in given if not -nvars <= x <= nvars)
        if beyond is not None:  # a model of another formula, not a model of this one
            raise ValueError(f"the model sets variable {abs(beyond)}, beyond the header's {nvars} variables of {path}")
        lits = arr[arr != 0]
        # truth[nvars + lit] == 1 iff lit is true; truth[nvars] == 2 marks a clause end
        truth = np.zeros(2 * nvars + 1, dtype=np.int8)
        truth[nvars + lits] = 1
        both = np.flatnonzero(truth[nvars + 1:] & truth[nvars - 1::-1][:nvars])
        if both.size:
            return ModelCheck(nvars, nclauses, contradiction=int(both[0]) + 1)
        truth[nvars] = 2

        def unassigned(lit: int) -> bool:
            return not truth[nvars + lit] and not truth[nvars - lit]

        carry = np.zeros(0, dtype=np.int64)
        index = 0  # clauses before the current chunk
        for ints in _array_chunks(f, path):
            if stop is not None and stop():
                raise Stopped(f"checking the model against {path}")
            if carry.size:
                ints = np.concatenate([carry, ints])
            if ints.size and (ints.max() > nvars or ints.min() < -nvars):
                bad = int(ints[np.abs(ints) > nvars][0])
                raise ValueError(f"{path}: literal {bad} outside the header's 1..{nvars}")
            vals = truth[nvars + ints]
            ends = np.flatnonzero(vals == 2)
            last = int(ends[-1]) if ends.size else -1
            carry = ints[last + 1:]
            if ends.size:
                true_so_far = np.cumsum(vals[: last + 1] == 1)
                per_clause = np.diff(np.concatenate([[0], true_so_far[ends]]))
                bad = np.flatnonzero(per_clause == 0)
                if bad.size:
                    i = int(bad[0])
                    start = int(ends[i - 1]) + 1 if i else 0
                    clause = tuple(int(x) for x in ints[start: int(ends[i])])
                    return ModelCheck(nvars, nclauses, index + i, clause, any(map(unassigned, clause)))
                index += int(ends.size)
        if carry.size:  # a last clause without its 0
            if not (truth[nvars + carry] == 1).any():
                clause = tuple(int(x) for x in carry)
                return ModelCheck(nvars, nclauses, index, clause, any(map(unassigned, clause)))
    return ModelCheck(nvars, nclauses)


def check_model(path: str | Path, assignment: Iterable[int]) -> int | None:
    """Index (0-based, file order) of the first clause ``assignment`` falsifies, or None.

    Unassigned variables make their literals false; see :func:`check_model_detail` for whether the
    falsified clause involves unassigned variables. Raises ValueError if the assignment sets a
    variable both ways or the file is malformed.
    """
    result = check_model_detail(path, assignment)
    if result.contradiction is not None:
        raise ValueError(result.describe())
    return result.falsified


def _at_most(bound: int) -> list[bytes]:
    """Regex alternatives matching the decimal numbers 1..bound (no sign, no leading zero)."""
    digits = str(bound)
    k = len(digits)
    branches = [rb"[1-9][0-9]{0,%d}" % (k - 2)] if k >= 2 else []
    for i, d in enumerate(digits):
        low = 1 if i == 0 else 0
        if int(d) > low:
            tail = rb"[0-9]{%d}" % (k - i - 1) if k - i - 1 else b""
            branches.append(digits[:i].encode() + b"[%d-%d]" % (low, int(d) - 1) + tail)
    branches.append(digits.encode())
    return branches


def _strict_body(nvars: int) -> re.Pattern[bytes]:
    """Regex for complete clause lines whose literals lie in -nvars..nvars.

    The range is part of the pattern, so one regex pass checks syntax and range without
    converting tokens; possessive quantifiers keep the match linear.
    """
    if nvars == 0:
        return re.compile(rb"(?:0\n)*+")
    literal = b"(?:" + b"|".join(_at_most(nvars)) + b")"
    return re.compile(rb"(?:(?:-?" + literal + rb" )*+0\n)*+")


def _strict_line_error(line: bytes, nvars: int) -> str:
    """Why one body line breaks the strict rules (called only for a line known to be bad)."""
    if not line:
        return "empty line (not allowed after the header)"
    if not line.strip():
        return "blank line (not allowed after the header)"
    if line.startswith(b"c"):
        return "comment after the header (comments are allowed only before it)"
    if line.startswith((b"%", b"p")):
        return f"trailing garbage {line[:40]!r}"
    if line != line.strip(b" "):
        return "leading or trailing white space"
    if b"\r" in line:
        return "carriage return (DOS line end)"
    if b"  " in line or b"\t" in line:
        return "literals must be separated by single spaces"
    tokens = line.split(b" ")
    for tok in tokens:
        if not _TOKEN_STRICT.fullmatch(tok):
            return f"not a literal: {tok[:40]!r}"
    if tokens[-1] != b"0":
        return "clause does not end in 0 on its line"
    if b"0" in tokens[:-1]:
        return "more than one clause on a line"
    for tok in tokens[:-1]:
        if abs(int(tok)) > nvars:
            return f"literal {tok.decode()} outside the header's 1..{nvars}"
    return "malformed clause line"  # pragma: no cover - every failure is named above


def strict_check(path: str | Path) -> tuple[int, int]:
    """Check the file against the SAT competition DIMACS rules; return (variables, clauses).

    Raises ValueError("path:line: what") at the first deviation.
    """
    with open_cnf(path) as f:
        lineno = 0
        nvars = nclauses = -1
        for raw in f:
            lineno += 1
            if raw.startswith(b"c"):
                continue
            m = _HEADER_STRICT.fullmatch(raw)
            if m is None:
                shown = raw.rstrip(b"\n")[:60]
                if raw.startswith(b"p"):
                    raise ValueError(f"{path}:{lineno}: header must be exactly 'p cnf VARIABLES CLAUSES' "
                                     f"with single spaces, got {shown!r}")
                raise ValueError(f"{path}:{lineno}: expected a comment ('c ...') or the 'p cnf' header "
                                 f"before any clause, got {shown!r}")
            nvars, nclauses = int(m.group(1)), int(m.group(2))
            break
        if nvars < 0:
            raise ValueError(f"{path}:{lineno}: no 'p cnf VARIABLES CLAUSES' header")
        count = 0
        body = _strict_body(nvars)
        for chunk in _line_chunks(f):
            if not chunk.endswith(b"\n"):
                chunk += b"\n"
            lines_here = chunk.count(b"\n")
            if body.fullmatch(chunk) is None:
                for i, line in enumerate(chunk.split(b"\n")[:-1]):
                    where = f"{path}:{lineno + 1 + i}"
                    well_formed = _LINE_STRICT.fullmatch(line) is not None
                    if count + i >= nclauses:
                        what = "a clause" if well_formed else _strict_line_error(line, nvars)
                        raise ValueError(f"{where}: more than the header's {nclauses} clauses: {what}")
                    if not well_formed or max(map(abs, map(int, line.split()))) > nvars:
                        raise ValueError(f"{where}: {_strict_line_error(line, nvars)}")
            if count + lines_here > nclauses:
                raise ValueError(f"{path}:{lineno + 1 + nclauses - count}: more than the header's "
                                 f"{nclauses} clauses: a clause")
            count += lines_here
            lineno += lines_here
        if count != nclauses:
            raise ValueError(f"{path}:{lineno}: {count} clauses but the header says {nclauses}")
    return nvars, nclauses
