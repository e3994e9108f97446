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
:mod:`pomsat.runners.solvers.run` decide what a signal means.

stdout may be given as its lines, read as they stream from the file (:func:`file_lines`), never
whole: a line longer than :data:`LINE_CAP` is an error, and with ``max_var`` a model with more
literals than the CNF has variables is an error found while reading, so what pomsat holds is
bounded by the formula, not by what the solver prints.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Iterable, Iterator

if TYPE_CHECKING:
    import numpy as np

from pomsat.compiler.errors import UsageError
from pomsat.compiler.result import SAT, UNKNOWN, UNSAT

_EXIT_FOR = {SAT: 10, UNSAT: 20}
_ANSWER_FOR_EXIT = {10: SAT, 20: UNSAT}


@dataclass(frozen=True)
class Parsed:
    """``answer``: what the output claims (SAT, UNSAT, UNKNOWN) or None if it claims nothing.

    ``assignment``: the model's literals for SAT, a numpy int64 array (None if none printed): a
    model has millions of literals, and a Python list of them costs 36 bytes each where the array
    costs 8. ``error``: why the output cannot be trusted (garbage, contradiction with the exit
    code, ...); None if it can.
    """

    answer: str | None
    assignment: np.ndarray | None = None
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


def literal_array(text: str, max_var: int | None = None) -> np.ndarray | None:
    """The literals of ``text`` (whitespace-separated, read as strictly as :func:`_literals`) as
    an int64 array, or None if any token is not a literal or is beyond ``max_var``; the caller
    then reads the text token by token to say where. One pass of numpy over the bytes, not a
    Python object per literal: minisat's result file for the paper's HW9 question has tens of
    millions of literals.

    >>> literal_array("1 -2\\n3 0").tolist(), literal_array("").size
    ([1, -2, 3, 0], 0)
    >>> [literal_array(t) for t in ("1_0", "+5", "01", "-0", "--1", "1-2", "1" * 19)]
    [None, None, None, None, None, None, None]
    >>> literal_array("7 -8", max_var=7) is None
    True
    """
    import numpy as np  # noqa: PLC0415  (start-up: numpy takes ~0.15 s to import, and only a solver's model needs it)
    try:
        data = text.encode("ascii")
    except UnicodeEncodeError:
        return None
    b = np.frombuffer(data, dtype=np.uint8)
    if not b.size:
        return np.zeros(0, dtype=np.int64)
    ws = (b == 32) | (b == 9) | (b == 10) | (b == 13)
    digit = (b >= 48) & (b <= 57)
    minus = b == 45
    if not (ws | digit | minus).all():
        return None
    prev_ws = np.concatenate(([True], ws[:-1]))
    next_ws = np.concatenate((ws[1:], [True]))
    at = np.flatnonzero(minus)  # a sign starts a token and is followed by 1-9
    if at.size and (at[-1] + 1 >= b.size or not prev_ws[at].all() or not ((b[at + 1] >= 49) & (b[at + 1] <= 57)).all()):
        return None
    if ((b == 48) & prev_ws & ~next_ws).any():  # no leading zeros
        return None
    starts = np.flatnonzero(~ws & prev_ws)
    ends = np.flatnonzero(~ws & next_ws) + 1
    if starts.size and (ends - starts - minus[starts]).max() > 18:
        return None
    if not starts.size:
        return np.zeros(0, dtype=np.int64)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            out = np.fromstring(text, dtype=np.int64, sep=" ")
        except ValueError:
            return None
    if out.size != starts.size:
        return None
    if max_var is not None and out.size and int(np.abs(out).max()) > max_var:
        return None
    return out


def _contradiction(assignment: np.ndarray) -> str | None:
    """The message for a variable set both ways, or None.

    >>> import numpy as np
    >>> _contradiction(np.array([1, -2, 2])), _contradiction(np.array([1, 1, -2]))
    ('model sets variable 2 both true and false', None)
    """
    import numpy as np  # noqa: PLC0415  (start-up: see literal_array)
    if not assignment.size:
        return None
    top = int(np.abs(assignment).max())
    pos = np.zeros(top + 1, dtype=bool)
    neg = np.zeros(top + 1, dtype=bool)
    pos[assignment[assignment > 0]] = True
    neg[-assignment[assignment < 0]] = True
    both = np.flatnonzero(pos & neg)
    return f"model sets variable {int(both[0])} both true and false" if both.size else None


_S_ANSWERS = {"SATISFIABLE": SAT, "UNSATISFIABLE": UNSAT, "UNKNOWN": UNKNOWN, "INDETERMINATE": UNKNOWN}


def _split_final_zero(lits: np.ndarray, max_var: int | None) -> tuple[np.ndarray, bool] | None:
    """The model before the final 0 and whether there was one, or None when a 0 stands anywhere
    but last or the model has more literals than the CNF's ``max_var`` variables.

    >>> import numpy as np
    >>> [(m.tolist(), t) for m, t in (_split_final_zero(np.array(x), 3) for x in ([1, -2, 0], [1]))]
    [([1, -2], True), ([1], False)]
    >>> _split_final_zero(np.array([1, 0, 2]), None), _split_final_zero(np.array([1, 2, 3, 4, 0]), 3)
    (None, None)
    """
    import numpy as np  # noqa: PLC0415  (start-up: see literal_array)
    zeros = np.count_nonzero(lits == 0)
    terminated = zeros == 1 and lits[-1] == 0
    if zeros > int(terminated):
        return None
    model = lits[:-1] if terminated else lits
    if max_var is not None and model.size > max_var:
        return None
    return model, bool(terminated)


def _value_lines(vlines: list[tuple[int, str]], where: str, max_var: int | None) -> tuple[np.ndarray, bool]:
    """The model of the ``v`` lines (their numbers and texts after ``v``) and whether its final 0
    was seen; ValueError naming the line of the first problem.

    One numpy pass over all of them (:func:`literal_array`) when they are well formed; otherwise
    line by line, to say which line is wrong and why.

    >>> model, terminated = _value_lines([(2, "1 -2"), (3, "3 0")], "stdout line", None)
    >>> model.tolist(), terminated
    ([1, -2, 3], True)
    """
    import numpy as np  # noqa: PLC0415  (start-up: see literal_array)
    fast = literal_array("\n".join(text for _, text in vlines), max_var)
    split = None if fast is None else _split_final_zero(fast, max_var)
    if split is not None:
        return split
    model: list[int] = []
    terminated = False
    for lineno, text in vlines:
        if terminated:
            raise ValueError(f"{where} {lineno}: value line after the model's final 0")
        lits = _literals(text.split(), f"{where} {lineno}", max_var)
        if 0 in lits:
            if lits.index(0) != len(lits) - 1:
                raise ValueError(f"{where} {lineno}: literals after the model's final 0")
            lits.pop()
            terminated = True
        model.extend(lits)
        if max_var is not None and len(model) > max_var:  # no model of the CNF is longer
            raise ValueError(f"{where} {lineno}: more literals than the CNF's {max_var} variables")
    return np.array(model, dtype=np.int64), terminated


def parse_competition(stdout: str | Iterable[str], model_file: str | None, returncode: int, *,
                      max_var: int | None = None, stdout_name: str = "stdout") -> Parsed:
    """The ``competition`` convention (``model_file`` is not used). ``stdout``: the text or its
    lines. ``stdout_name`` names the text in messages (``stdout line 3: ...``).

    The value lines are kept as text and read at the end, all at once; once they hold more text
    than any model of the CNF could (``max_var``), they are read there and then, so a solver that
    prints too much is stopped at the line where the literals pass the CNF's variables.

    >>> parse_competition("s SATISFIABLE\\nv 1 -2 0", None, 10).assignment.tolist()
    [1, -2]
    >>> parse_competition(iter(["s SATISFIABLE", "v 1 1 1 0"]), None, 10, max_var=2).error
    "stdout line 2: more literals than the CNF's 2 variables"
    """
    where = f"{stdout_name} line" if stdout_name else "line"
    answers: list[str] = []
    vlines: list[tuple[int, str]] = []
    vchars = 0
    # a model of the CNF: at most max_var + 1 literals of len(str(max_var)) + 2 characters with
    # their sign and space, and "v " and a newline per line
    vcap = float("inf") if max_var is None else (len(str(max_var)) + 2) * (max_var + 1)
    has_v = False

    def first_error(message: str) -> Parsed:  # a value line before it may be wrong already
        try:
            _value_lines(vlines, where, max_var)
        except ValueError as exc:
            return Parsed(None, error=str(exc))
        return Parsed(None, error=message)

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
                    return first_error(f"{where} {lineno}: unknown solution line {_short(line)!r}")
                answers.append(_S_ANSWERS[word])
                continue
            if head == "v " or line == "v":
                has_v = True
                vlines.append((lineno, line[2:]))
                vchars += len(line)
                if vchars > vcap:  # more text than any model of the CNF: read it now, to say where
                    _value_lines(vlines, where, max_var)
                    vcap = 2 * vcap + 3 * len(vlines)  # only odd spacing: go on, and look again at twice the text
                continue
            return first_error(f"{where} {lineno}: not a c, s or v line: {_short(line)!r}")
        model, terminated = _value_lines(vlines, where, max_var)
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
    text = (model_file or "").lstrip()
    first = re.match(r"\S+", text)
    if first is None:
        if returncode < 0:
            return Parsed(None)
        return Parsed(None, error=f"empty or missing result file (exit code {returncode})")
    head, rest = first.group(), text[first.end():]
    if head not in _MINISAT_FILE:
        return Parsed(None, error=f"result file starts with {_short(head)!r}, not SAT/UNSAT/INDET")
    answer = _MINISAT_FILE[head]
    if said and said != {answer}:
        return Parsed(answer, error=f"result file says {answer} but stdout says {said.pop()}")
    error = _exit_error(answer, returncode)
    if error:
        return Parsed(answer, error=error)
    if answer != SAT:
        if rest.strip():
            return Parsed(answer, error=f"literals in the result file with answer {answer}")
        return Parsed(answer)
    fast = literal_array(rest, max_var)  # the common case: one numpy pass, no object per literal
    if fast is not None and not fast.size:
        return Parsed(SAT, None)
    split = None if fast is None else _split_final_zero(fast, max_var)
    if split is not None and split[1]:
        error = _contradiction(split[0])
        return Parsed(SAT, None if error else split[0], error)
    try:  # something is wrong: read it line by line to say where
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
    import numpy as np  # noqa: PLC0415  (start-up: see literal_array)
    model = np.array(lits, dtype=np.int64)
    error = _contradiction(model)
    return Parsed(SAT, None if error else model, error)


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
