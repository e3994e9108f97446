"""Streams clauses to a DIMACS CNF file exactly as the SAT competition specifies.

Clauses arrive in blocks (numpy arrays of equal-width clauses), so formatting runs at C speed.
The exact ``p cnf V C`` header needs the clause count before the first clause: encoders are run
twice, first into a :class:`ClauseCounter` (no formatting, no I/O), then into a
:class:`DimacsWriter`, which checks that the second run produced exactly what was declared.
Both sinks take an optional ``stop`` callable, asked every few thousand clauses; when it says
True the sink raises :class:`~pomsat.compiler.errors.Stopped` (a deadline or a cancelled
attempt: the caller decides, this module reads no clock).
The GBD hash is gbd-tools' (the Global Benchmark Database's ``gbdhash``, gbd-tools 5.3.2 with its
``gbdc`` extension): MD5 over the clause tokens -- comment and header lines dropped -- joined by
single spaces, with no trailing newline. It is computed while writing.
``.cnf.gz`` and ``.cnf.xz`` are compressed on the fly.
"""

from __future__ import annotations

import gzip
import hashlib
import lzma
from pathlib import Path
from typing import IO, Callable, Iterable, Protocol, Sequence

import numpy as np

from pomsat.compiler.errors import Stopped, UsageError
from pomsat.compiler.text import one_line

#: rows formatted per string-formatting call: bounds the memory of one chunk of text
_CHUNK_ROWS = 65536
#: clauses between two questions to a sink's ``stop`` callable
_POLL_CLAUSES = 4096


class _Poll:
    """Asks ``stop`` once every :data:`_POLL_CLAUSES` clauses; raises :class:`Stopped` when it says so.

    >>> poll = _Poll(lambda: True)
    >>> poll(10)
    >>> try:
    ...     poll(_POLL_CLAUSES)
    ... except Stopped as exc:
    ...     print(exc)
    stopped by the caller after 4106 clauses
    """

    def __init__(self, stop: Callable[[], bool] | None) -> None:
        self.stop = stop
        self.seen = 0
        self._next = _POLL_CLAUSES

    def __call__(self, clauses: int) -> None:
        self.seen += clauses
        if self.stop is not None and self.seen >= self._next:
            self._next = self.seen + _POLL_CLAUSES
            if self.stop():
                raise Stopped(f"stopped by the caller after {self.seen} clauses")


_POW10 = 10 ** np.arange(19, dtype=np.int64)  # every int64 has at most 19 digits


def format_block(lits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DIMACS text of equal-width clauses as a byte array, and the positions of its newlines.

    Vectorised: every literal gets a fixed-width cell (sign, digits, space) filled a decimal
    digit at a time, then the cells' unused bytes are dropped; 1.5-2 times faster than one
    Python ``%`` per literal, which was most of a big ``pomsat compile``'s time.

    >>> text, ends = format_block(np.array([[1, -23], [-4, 560]]))
    >>> text.tobytes(), ends.tolist()
    (b'1 -23 0\\n-4 560 0\\n', [7, 16])
    """
    n, w = lits.shape
    if n == 0:
        return np.zeros(0, dtype=np.uint8), np.zeros(0, dtype=np.int64)
    a = np.abs(lits)
    top = int(a.max()) if a.size else 0
    digits = 1
    while digits < len(_POW10) and top >= _POW10[digits]:
        digits += 1
    cell = digits + 2
    planes = np.empty((cell, n, w), dtype=np.uint8)  # one contiguous plane per byte of a cell
    shown = np.empty((cell, n, w), dtype=bool)
    rest = a.astype(np.uint32) if top < 1 << 32 else a.astype(np.uint64)
    for k in range(digits):  # the last digit first
        q = rest // 10
        np.add(rest - q * 10, 48, out=planes[digits - k], casting="unsafe")
        rest = q
    planes[0] = 45  # "-"
    planes[digits + 1] = 32  # " "
    np.less(lits, 0, out=shown[0])
    shown[digits] = shown[digits + 1] = True
    for j in range(1, digits):  # digit plane digits - j is written when the literal has > j digits
        np.greater_equal(a, _POW10[j], out=shown[digits - j])
    lines = np.empty((n, w * cell + 2), dtype=np.uint8)
    lines[:, :-2].reshape(n, w, cell)[...] = planes.transpose(1, 2, 0)
    lines[:, -2] = 48  # "0"
    lines[:, -1] = 10  # newline
    keep = np.empty(lines.shape, dtype=bool)
    keep[:, :-2].reshape(n, w, cell)[...] = shown.transpose(1, 2, 0)
    keep[:, -2:] = True
    return lines[keep], np.cumsum(keep.sum(axis=1)) - 1


class ClauseSink(Protocol):
    def block(self, lits: np.ndarray) -> None:
        """Add ``lits.shape[0]`` clauses of width ``lits.shape[1]`` (nonzero int literals)."""

    def clause(self, lits: Sequence[int]) -> None:
        """Add one clause."""


class ClauseCounter:
    """A sink that only counts clauses (and literals, for statistics) per family label.

    With ``keep_bytes`` it also keeps a copy of the clauses while they take no more than that
    many bytes, so that a small instance is written by :meth:`replay` instead of running its
    encoder a second time (:attr:`kept` is None once the budget is exceeded).

    >>> c = ClauseCounter(keep_bytes=1 << 10); c.block(np.array([[1, -2], [2, 3]]))
    >>> c.clauses, c.max_var, len(c.kept)
    (2, 3, 1)
    """

    def __init__(self, stop: Callable[[], bool] | None = None, keep_bytes: int = 0) -> None:
        self._poll = _Poll(stop)
        self.clauses = 0
        self.literals = 0
        self.max_var = 0  # the header's V: the largest variable that occurs
        self.by_label: dict[str, int] = {}
        self.label = "other"
        self._budget = keep_bytes
        self.kept: list[np.ndarray] | None = [] if keep_bytes > 0 else None

    def _keep(self, lits: np.ndarray) -> None:
        if self.kept is None:
            return
        self._budget -= lits.nbytes
        if self._budget < 0:
            self.kept = None
        else:
            self.kept.append(np.array(lits, dtype=np.int64, copy=True))

    def block(self, lits: np.ndarray) -> None:
        n = int(lits.shape[0])
        if n == 0:
            return
        self._poll(n)
        self.clauses += n
        self.literals += n * int(lits.shape[1])
        self.max_var = max(self.max_var, int(np.abs(lits).max()))
        self.by_label[self.label] = self.by_label.get(self.label, 0) + n
        self._keep(lits)

    def clause(self, lits: Sequence[int]) -> None:
        self._poll(1)
        self.clauses += 1
        self.literals += len(lits)
        self.max_var = max([self.max_var, *(abs(x) for x in lits)])
        self.by_label[self.label] = self.by_label.get(self.label, 0) + 1
        self._keep(np.array([list(lits)], dtype=np.int64).reshape(1, len(lits)))

    def replay(self, sink: "ClauseSink") -> None:
        """Send the kept clauses, in their order, to ``sink``."""
        if self.kept is None:
            raise RuntimeError("internal error: the clauses were not kept")
        for lits in self.kept:
            sink.block(lits)


def open_output(path: Path) -> IO[bytes]:
    name = path.name
    if name.endswith(".gz"):  # no time stamp: the same clauses give the same bytes
        return gzip.GzipFile(path, "wb", compresslevel=6, mtime=0)  # type: ignore[return-value]
    if name.endswith(".xz"):
        return lzma.open(path, "wb", format=lzma.FORMAT_XZ, check=lzma.CHECK_CRC64, preset=3)
    return open(path, "wb", buffering=1 << 20)


class DimacsWriter:
    """Writes header comments, the exact header, then clause blocks; hashes as it goes."""

    def __init__(self, path: Path, num_vars: int, num_clauses: int, comments: Iterable[str] = (),
                 stop: Callable[[], bool] | None = None) -> None:
        self._poll = _Poll(stop)
        self.path = Path(path)
        self.num_vars = num_vars
        self.declared = num_clauses
        self.written = 0
        self.label = "other"
        self._md5 = hashlib.md5()
        self._started = False
        try:
            self._out = open_output(self.path)
        except OSError as exc:
            raise UsageError(f"{self.path}: cannot write the CNF: {exc.strerror or exc}") from None
        # a comment is one line whatever it holds: a newline in a name must not start a clause
        head = "".join(f"c {one_line(line, ascii=True)}\n" if line else "c\n" for line in comments)
        self._out.write(head.encode() + f"p cnf {num_vars} {num_clauses}\n".encode())

    def _emit(self, text: bytes) -> None:
        self._out.write(text)
        body = text[:-1].replace(b"\n", b" ")
        self._md5.update(b" " + body if self._started else body)
        self._started = True

    def block(self, lits: np.ndarray) -> None:
        n, w = lits.shape
        if n == 0:
            return
        for start in range(0, n, _CHUNK_ROWS):
            chunk = lits[start:start + _CHUNK_ROWS]
            self._poll(len(chunk))  # per chunk: a block of millions of clauses stops within one chunk
            text, ends = format_block(chunk)
            self._out.write(text.data)
            text[ends] = 32  # the hash joins the clauses with single spaces
            if self._started:
                self._md5.update(b" ")
            self._md5.update(text[:-1].data)
            self._started = True
        self.written += n

    def clause(self, lits: Sequence[int]) -> None:
        self._poll(1)
        self._emit(("".join(f"{x} " for x in lits) + "0\n").encode())
        self.written += 1

    def close(self) -> str:
        """Finish the file; returns the GBD hash. Raises if the count differs from the header."""
        self._out.close()
        if self.written != self.declared:
            raise RuntimeError(
                f"internal error: {self.path} declares {self.declared} clauses but {self.written} were written"
            )
        return self._md5.hexdigest()

    def abort(self) -> None:
        self._out.close()


def gbd_hash_of_file(path: Path) -> str:
    """GBD hash of an existing DIMACS file (plain, ``.gz`` or ``.xz``), as gbd-tools computes it:
    every token outside comment and header lines, joined by single spaces, no trailing newline,
    through MD5. Streaming.

    >>> import tempfile, hashlib
    >>> p = Path(tempfile.mkdtemp()) / "t.cnf"
    >>> _ = p.write_text("c made by hand\\np cnf 3 2\\n1 -2 0\\n3  0\\n")
    >>> gbd_hash_of_file(p) == hashlib.md5(b"1 -2 0 3 0").hexdigest()
    True
    """
    md5 = hashlib.md5()
    first = True
    from pomsat.compiler.cnfcheck import open_cnf  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    with open_cnf(path) as f:
        for raw in f:
            line = raw.strip()
            if not line or line[:1] in (b"c", b"p"):
                continue
            toks = line.split()
            if not toks:
                continue
            chunk = b" ".join(toks)
            md5.update(chunk if first else b" " + chunk)
            first = False
    return md5.hexdigest()
