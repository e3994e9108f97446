"""Turns what a SAT solver printed into an answer, a model and, if the output is not trustworthy, an error.

Solvers differ only in how they report, so each *output convention* is one small parser, keyed by the
convention's name in :data:`PARSERS` (never by a solver's name). A registry entry names its
convention; supporting a new kind of solver output means adding one function here.

* ``competition``: SAT competition output. Every stdout line is a comment (``c``), the one
  solution line (``s SATISFIABLE|UNSATISFIABLE|UNKNOWN|INDETERMINATE``) or a value line (``v``,
  the last one terminated by ``0``). Exit code 10 means SAT and 20 UNSAT; they must agree with the
  ``s`` line. No ``s`` line with exit 0 is UNKNOWN (cadical prints ``c UNKNOWN`` at its own limit).
* ``minisat``: the result file (``SAT`` then the model ending in ``0``, ``UNSAT`` or ``INDET``),
  cross-checked against the ``SATISFIABLE``/``UNSATISFIABLE``/``INDETERMINATE`` line on stdout
  and the exit code (10/20, 0 for INDET).

Literals are read strictly: only ASCII ``-?[1-9][0-9]*`` and ``0`` (no ``+5``, no ``1_0``, no
non-ASCII digits, which Python's ``int`` would take), and with ``max_var`` (the CNF header's
variable count) a literal beyond it is an error naming the line.

A negative return code (killed by a signal) is never a contradiction here: the executor and
:mod:`runners.solver_run` decide what a signal means.

stdout may be given as its lines, read as they stream from the file (:func:`file_lines`), never
whole: a line longer than :data:`LINE_CAP` is an error, and with ``max_var`` a model with more
literals than the CNF has variables is an error found while reading, so what pomsat holds is
bounded by the formula, not by what the solver prints.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator

from pomsat.compiler.errors import UsageError
from pomsat.compiler.result import SAT, UNKNOWN, UNSAT

_EXIT_FOR = {SAT: 10, UNSAT: 20}
_ANSWER_FOR_EXIT = {10: SAT, 20: UNSAT}


@dataclass(frozen=True)
class Parsed:
    """``answer``: what the output claims (SAT, UNSAT, UNKNOWN) or None if it claims nothing.

    ``assignment``: the model's literals for SAT (None if none printed). ``error``: why the output
    cannot be trusted (garbage, contradiction with the exit code, ...); None if it can.
    """

    answer: str | None
    assignment: list[int] | None = None
    error: str | None = None


Parser = Callable[..., Parsed]  # (stdout, model file text, return code, *, max_var, stdout_name)

_LITERAL = re.compile(r"-?[1-9][0-9]*|0")
#: a line of literals that need no further check (at most 18 digits, as below), one regex match
_LITERALS = re.compile(r"(?:-?[1-9][0-9]{0,17}|0)(?: (?:-?[1-9][0-9]{0,17}|0))*")

#: longest stdout line (bytes) pomsat reads; longer is an error, not a memory burden
LINE_CAP = 1 << 20


def file_lines(path: str | os.PathLike[str], cap: int = LINE_CAP) -> Iterator[str]:
    """The lines of an output file, decoded, one at a time; ValueError on a line over ``cap``.

    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".out") as f:
    ...     _ = f.write("s SATISFIABLE\\nv 1 0\\n"); f.flush()
    ...     list(file_lines(f.name))
    ['s SATISFIABLE', 'v 1 0']
    """
    with open(path, "rb") as f:
        for number, raw in enumerate(iter(lambda: f.readline(cap + 1), b""), 1):
            if len(raw) > cap:
                raise ValueError(f"stdout line {number}: longer than {cap // 1024} KB")
            yield raw.rstrip(b"\r\n").decode(errors="replace")


def _as_lines(text: str | Iterable[str]) -> Iterable[str]:
    return text.splitlines() if isinstance(text, str) else text


def _short(line: str) -> str:
    return line if len(line) <= 60 else line[:57] + "..."


def _exit_error(answer: str, returncode: int) -> str | None:
    """Why ``returncode`` contradicts ``answer`` (signals and exit 0 never do for SAT/UNSAT)."""
    if returncode < 0:
        return None
    if answer in _EXIT_FOR:
        if returncode not in (0, _EXIT_FOR[answer]):
            return f"answer {answer} but exit code {returncode}"
        return None
    if returncode in _ANSWER_FOR_EXIT:
        return f"answer {answer} but exit code {returncode} ({_ANSWER_FOR_EXIT[returncode]})"
    return None


def _literals(tokens: list[str], where: str, max_var: int | None = None) -> list[int]:
    """The tokens as literals, strictly (see the module's text); ValueError naming ``where``.

    >>> _literals(["1", "-2", "0"], "line 1")
    [1, -2, 0]
    >>> _literals(["1_0"], "line 3")
    Traceback (most recent call last):
    ...
    ValueError: line 3: not a literal: '1_0'
    >>> _literals(["44"], "line 2", max_var=39)
    Traceback (most recent call last):
    ...
    ValueError: line 2: literal 44 beyond the CNF's 39 variables
    """
    if tokens and _LITERALS.fullmatch(" ".join(tokens)):  # the common case in one match
        out = list(map(int, tokens))
        if max_var is None or max(max(out), -min(out)) <= max_var:
            return out
    out = []
    for t in tokens:
        if not _LITERAL.fullmatch(t):
            raise ValueError(f"{where}: not a literal: {_short(t)!r}")
        bound = f"the CNF's {max_var}" if max_var is not None else "any CNF's"
        if len(t) - t.startswith("-") > 18:  # no CNF has that many variables (and int() of
            raise ValueError(f"{where}: literal {_short(t)} beyond {bound} variables")  # 10**4 digits is refused)
        lit = int(t)
        if max_var is not None and abs(lit) > max_var:
            raise ValueError(f"{where}: literal {lit} beyond {bound} variables")
        out.append(lit)
    return out


def _contradiction(assignment: list[int]) -> str | None:
    seen = set(assignment)
    for lit in assignment:
        if -lit in seen:
            return f"model sets variable {abs(lit)} both true and false"
    return None


_S_ANSWERS = {"SATISFIABLE": SAT, "UNSATISFIABLE": UNSAT, "UNKNOWN": UNKNOWN, "INDETERMINATE": UNKNOWN}


def parse_competition(stdout: str | Iterable[str], model_file: str | None, returncode: int, *,
                      max_var: int | None = None, stdout_name: str = "stdout") -> Parsed:
    """The ``competition`` convention (``model_file`` is not used). ``stdout``: the text or its
    lines. ``stdout_name`` names the text in messages (``stdout line 3: ...``).

    >>> parse_competition("s SATISFIABLE\\nv 1 -2 0", None, 10).assignment
    [1, -2]
    >>> parse_competition(iter(["s SATISFIABLE", "v 1 1 1 0"]), None, 10, max_var=2).error
    "stdout line 2: more literals than the CNF's 2 variables"
    """
    where = f"{stdout_name} line" if stdout_name else "line"
    answers: list[str] = []
    model: list[int] = []
    has_v = terminated = False
    try:
        for lineno, line in enumerate(_as_lines(stdout), 1):
            if not line.strip():
                continue
            head = line[:2]
            if line == "c" or head in ("c ", "c\t"):
                continue
            if head == "s " or line == "s":
                word = line[2:].strip()
                if word not in _S_ANSWERS:
                    return Parsed(None, error=f"{where} {lineno}: unknown solution line {_short(line)!r}")
                answers.append(_S_ANSWERS[word])
                continue
            if head == "v " or line == "v":
                has_v = True
                if terminated:
                    return Parsed(None, error=f"{where} {lineno}: value line after the model's final 0")
                lits = _literals(line[2:].split(), f"{where} {lineno}", max_var)
                if 0 in lits:
                    if lits.index(0) != len(lits) - 1:
                        return Parsed(None, error=f"{where} {lineno}: literals after the model's final 0")
                    lits.pop()
                    terminated = True
                model.extend(lits)
                if max_var is not None and len(model) > max_var:  # no model of the CNF is longer
                    return Parsed(None, error=f"{where} {lineno}: more literals than the CNF's {max_var} variables")
                continue
            return Parsed(None, error=f"{where} {lineno}: not a c, s or v line: {_short(line)!r}")
    except ValueError as exc:
        return Parsed(None, error=str(exc))
    if len(answers) > 1:
        return Parsed(None, error=f"{len(answers)} solution lines ({', '.join(answers)})")
    if not answers:
        if has_v:
            return Parsed(None, error="value lines without a solution line")
        if returncode < 0:
            return Parsed(None)
        if returncode == 0:
            return Parsed(UNKNOWN)
        if returncode in _ANSWER_FOR_EXIT:
            return Parsed(None, error=f"exit code {returncode} ({_ANSWER_FOR_EXIT[returncode]}) but no s line")
        return Parsed(None, error=f"exit code {returncode} and no s line")
    answer = answers[0]
    error = _exit_error(answer, returncode)
    if error:
        return Parsed(answer, error=error)
    if answer != SAT:
        if has_v:
            return Parsed(answer, error=f"value lines with answer {answer}")
        return Parsed(answer)
    if not has_v:
        return Parsed(SAT, None)
    if not terminated:
        return Parsed(SAT, error="model not terminated by 0")
    error = _contradiction(model)
    return Parsed(SAT, None if error else model, error)


_MINISAT_STDOUT = {"SATISFIABLE": SAT, "UNSATISFIABLE": UNSAT, "INDETERMINATE": UNKNOWN}
_MINISAT_FILE = {"SAT": SAT, "UNSAT": UNSAT, "INDET": UNKNOWN}


def parse_minisat(stdout: str | Iterable[str], model_file: str | None, returncode: int, *,
                  max_var: int | None = None, stdout_name: str = "stdout") -> Parsed:
    """The ``minisat`` convention: the result file, checked against stdout (the text or its
    lines) and the exit code."""
    try:
        said = {_MINISAT_STDOUT[w] for w in (line.strip() for line in _as_lines(stdout)) if w in _MINISAT_STDOUT}
    except ValueError as exc:
        return Parsed(None, error=str(exc))
    if len(said) > 1:
        return Parsed(None, error=f"stdout says {' and '.join(sorted(said))}")
    tokens = (model_file or "").split()
    if not tokens:
        if returncode < 0:
            return Parsed(None)
        return Parsed(None, error=f"empty or missing result file (exit code {returncode})")
    head, rest = tokens[0], tokens[1:]
    if head not in _MINISAT_FILE:
        return Parsed(None, error=f"result file starts with {_short(head)!r}, not SAT/UNSAT/INDET")
    answer = _MINISAT_FILE[head]
    if said and said != {answer}:
        return Parsed(answer, error=f"result file says {answer} but stdout says {said.pop()}")
    error = _exit_error(answer, returncode)
    if error:
        return Parsed(answer, error=error)
    if answer != SAT:
        if rest:
            return Parsed(answer, error=f"literals in the result file with answer {answer}")
        return Parsed(answer)
    try:
        lits: list[int] = []
        seen_head = False
        for lineno, line in enumerate((model_file or "").splitlines(), 1):
            words = line.split()
            if words and not seen_head:  # the first word is the answer (SAT), literals may follow
                words, seen_head = words[1:], True
            lits += _literals(words, f"result file line {lineno}", max_var)
            if max_var is not None and len(lits) > max_var + 1:  # + the final 0
                return Parsed(SAT, error=f"result file line {lineno}: more literals than the CNF's {max_var} variables")
    except ValueError as exc:
        return Parsed(SAT, error=str(exc))
    if not lits:
        return Parsed(SAT, None)
    if lits[-1] != 0 or lits.count(0) != 1:
        return Parsed(SAT, error="result file model is not one list of literals ending in 0")
    lits.pop()
    error = _contradiction(lits)
    return Parsed(SAT, None if error else lits, error)


#: output conventions by name; a registry entry's ``convention`` must be a key here
PARSERS: dict[str, Parser] = {
    "competition": parse_competition,
    "minisat": parse_minisat,
}


def parse(convention: str, stdout_text: str | Iterable[str], model_file_text: str | None, returncode: int, *,
          max_var: int | None = None, stdout_name: str = "stdout") -> Parsed:
    """Parse one run's output by its convention's parser; ``stdout_text``: the text or its lines
    (:func:`file_lines`); ``max_var``: the CNF's variable count (a literal beyond it, or more
    literals than that, makes the output untrustworthy)."""
    try:
        parser = PARSERS[convention]
    except KeyError:
        raise UsageError(f"unknown output convention {convention!r} (known: {', '.join(sorted(PARSERS))})") from None
    return parser(stdout_text, model_file_text, returncode, max_var=max_var, stdout_name=stdout_name)
