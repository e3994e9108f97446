"""Reader of Storm's explicit DRN format, for POMDPs (and MDPs) exported by Storm/PRISM.

It exists because Storm is the common source of benchmark POMDPs. The format, as Storm writes it::

    @type: POMDP
    @parameters
    <empty: a parametric model is rejected>
    @reward_models
    <names>
    @nr_states
    15
    @nr_choices
    54
    @model
    state 0 {6} init            # state number, {observation}, labels ("quoted" if needed)
    \taction east               # action label (__NOLABEL__ for unlabelled choices), [rewards]
    \t\t2 : 1                     # successor : probability (decimal, or rational 1/3)

A reward vector ``[..]`` may stand before or after the observation. States are named by their
number, actions by their label, observations by the number in braces; the states labelled
``init`` form the initial support (uniform). DRN carries no targets: they come from
``--target label:goal`` and friends (:mod:`pomsat.compiler.targets`). ``@type: MDP`` is read as a fully
observable POMDP (every state its own observation).

Parsing is line by line with string methods only (no regular expressions), so that files of tens
of thousands of states take seconds.
"""

from __future__ import annotations

import os
from fractions import Fraction
from typing import Iterable, Sequence

from pomsat.compiler.errors import ModelError
from pomsat.compiler.model import Pomdp, PomdpBuilder, parse_probability, why_not
from pomsat.compiler.targets import apply_specs

TYPES = ("POMDP", "MDP")
#: the most states a DRN text without a known size may declare (a file is bounded by its size: every
#: state takes a line ``state N ...`` of at least :data:`STATE_LINE_BYTES` bytes)
MAX_STATES = 100_000_000
STATE_LINE_BYTES = 8
HEADERS = ("@type:", "@value_type:", "@parameters", "@placeholders", "@reward_models", "@nr_states", "@nr_choices", "@model")


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    """Read a ``.drn`` file."""
    try:
        with open(path, encoding="utf-8") as fh:
            return parse_drn(fh, path, targets, avoid, size_bytes=os.fstat(fh.fileno()).st_size)
    except UnicodeDecodeError as exc:
        raise ModelError(f"not a UTF-8 text file ({exc.reason})", path) from None
    except OSError as exc:
        raise ModelError(f"cannot read the model file: {exc.strerror}", path) from exc


def parse_drn(
    lines: Iterable[str],
    path: str | None,
    targets: Sequence[str] = (),
    avoid: Sequence[str] = (),
    name: str | None = None,
    size_bytes: int | None = None,
) -> Pomdp:
    """Parse DRN text given as an iterable of lines (a file object works); ``size_bytes``, the
    text's size if known, bounds the states it may declare (see :data:`MAX_STATES`)."""
    return _DrnParser(path, name, size_bytes).parse(_PushBack(enumerate(lines, 1)), targets, avoid)


def _split_labels(text: str, err: "_Err") -> list[str]:
    """Whitespace-separated labels, each optionally in double quotes (which may hold spaces)."""
    if '"' not in text:
        return text.split()
    out: list[str] = []
    i, n = 0, len(text)
    while i < n:
        if text[i].isspace():
            i += 1
        elif text[i] == '"':
            j = text.find('"', i + 1)
            if j < 0:
                raise err("unterminated quoted label (expected a closing \")")
            out.append(text[i + 1 : j])
            i = j + 1
        else:
            j = i
            while j < n and not text[j].isspace():
                j += 1
            out.append(text[i:j])
            i = j
    return out


class _Err:
    """Makes ModelErrors for the current line."""

    def __init__(self, path: str | None) -> None:
        self.path = path
        self.line: int | None = None

    def __call__(self, message: str, line: int | None = None) -> ModelError:
        return ModelError(message, self.path, line if line is not None else self.line)


class _DrnParser:
    def __init__(self, path: str | None, name: str | None, size_bytes: int | None = None) -> None:
        self.path = path
        self.size_bytes = size_bytes
        self.err = _Err(path)
        stem = os.path.splitext(os.path.basename(path))[0] if path else "model"
        self.builder = PomdpBuilder(path, name or stem)
        self.model_type: str | None = None
        self.nr_states: int | None = None
        self.nr_choices: int | None = None
        self.placeholders: dict[str, str] = {}

    # -- header ---------------------------------------------------------------------------------
    def header(self, it: "_PushBack") -> None:
        err = self.err
        for lineno, raw in it:
            err.line = lineno
            line = raw.strip()
            if not line or line.startswith("//"):
                continue
            if line.startswith("@type:"):
                kind = line[6:].strip()
                if kind not in TYPES:
                    raise err(f"@type {kind or '(empty)'} is not supported: pomsat reads POMDP and MDP models")
                self.model_type = kind
            elif line.startswith("@value_type:"):
                vt = line[12:].strip()
                if vt not in ("double", "rational"):
                    raise err(f"@value_type {vt} is not supported (expected double or rational; parametric and interval models are not)")
            elif line == "@parameters":
                params = self.next_line(it, "the parameter list (empty for a non-parametric model)")
                if params.strip():
                    raise err(f"parametric models are not supported (parameters: {params.strip()}); instantiate them first")
            elif line == "@placeholders":
                self.read_placeholders(it)
            elif line == "@reward_models":
                self.next_line(it, "the reward model names")
            elif line == "@nr_states":
                self.nr_states = self.next_int(it, "@nr_states")
                self.check_states(self.nr_states)
            elif line == "@nr_choices":
                self.nr_choices = self.next_int(it, "@nr_choices")
            elif line == "@model":
                if self.model_type is None:
                    raise err("@model before @type (expected @type: POMDP)")
                if self.nr_states is None:
                    raise err("@model before @nr_states (expected the number of states)")
                return
            else:
                raise err(f"expected a header line ({', '.join(HEADERS)}), got {line[:60]!r}")
        raise err("the file ends before @model (is this a DRN file?)")

    def check_states(self, n: int) -> None:
        """Refuse a declared number of states the text cannot hold (before a name is made for each:
        a 200-byte file declaring 10^12 states took the machine's memory)."""
        size = self.size_bytes
        most = MAX_STATES if size is None else min(MAX_STATES, size // STATE_LINE_BYTES + 1)
        if n > most:
            held = (f"a file of {size} bytes holds at most {most} `state N` lines" if size is not None and most < MAX_STATES
                    else f"pomsat reads DRN models of up to {MAX_STATES} states")
            raise self.err(f"@nr_states is {n}, but {held}")

    def next_line(self, it: Iterable[tuple[int, str]], what: str) -> str:
        for lineno, raw in it:
            self.err.line = lineno
            return raw.rstrip("\r\n")
        raise self.err(f"the file ends where {what} was expected")

    def next_int(self, it: Iterable[tuple[int, str]], key: str) -> int:
        text = self.next_line(it, f"the number after {key}").strip()
        try:
            if len(text) > 30:
                raise ValueError(text)
            value = int(text)
        except ValueError:
            raise self.err(f"expected a whole number after {key}, got {text!r}") from None
        if value < 0:
            raise self.err(f"expected a non-negative number after {key}, got {value}")
        return value

    def read_placeholders(self, it: "_PushBack") -> None:
        # As in Storm, the block of `$name : value` lines ends at the next line starting with '@'.
        for lineno, raw in it:
            line = raw.strip()
            if line.startswith("@"):
                it.push((lineno, raw))
                return
            self.err.line = lineno
            if not line or line.startswith("//"):
                continue
            key, sep, value = line.partition(":")
            if not sep or not key.strip().startswith("$"):
                raise self.err(f"expected a placeholder `$name : value`, got {line[:60]!r}")
            self.placeholders[key.strip()[1:]] = value.strip()

    # -- body -----------------------------------------------------------------------------------
    def parse(self, it: "_PushBack", targets: Sequence[str], avoid: Sequence[str]) -> Pomdp:
        self.header(it)
        err = self.err
        b = self.builder
        n = self.nr_states or 0
        names = [str(i) for i in range(n)]
        b.declare_states(names)
        pomdp = self.model_type == "POMDP"

        labels: dict[str, set[str]] = {}
        obs_of: dict[str, str] = {}
        state_line: dict[str, int] = {}
        has_action: set[str] = set()
        choices = 0
        state: str | None = None
        action: str | None = None
        actions_here: set[str] = set()
        placeholders = self.placeholders
        add = b.add_transition
        probs: dict[str, Fraction | float] = {}
        # the current choice's transitions: given to the builder as one row (arrays, no Python
        # object per transition) when it is complete; entry by entry, with their lines, when the
        # row needs the checks (a successor twice, out of range, a wrong sum)
        row: dict[str, Fraction | float] = {}
        entries: list[tuple[str, Fraction | float, int]] = []
        choice_line = 0

        def flush() -> None:
            if action is None or state is None:
                return
            if len(row) == len(entries) and entries and b.try_add_row(state, action, row):
                row.clear()
                entries.clear()
                return
            b.enable_action(state, action, choice_line)
            for succ_, value_, line_ in entries:
                try:
                    add(state, action, succ_, value_, line_)
                except ModelError:
                    if int(succ_) >= n:
                        raise ModelError(f"successor {succ_} is out of range (@nr_states is {n}: expected 0..{n - 1})",
                                         self.path, line_) from None
                    raise
            row.clear()
            entries.clear()

        for lineno, raw in it:
            line = raw.strip()
            if not line or line.startswith("//"):
                continue
            if line.startswith("state "):
                flush()
                err.line = lineno
                state, obs, labs = self.state_line(line[6:], pomdp)
                if not (0 <= int(state) < n):
                    raise err(f"state number {state} is out of range (@nr_states is {n}: expected 0..{n - 1})")
                if state in state_line:
                    raise err(f"state {state} is listed twice (first on line {state_line[state]})")
                state_line[state] = lineno
                if pomdp:
                    b.set_observation(state, obs, lineno)
                    obs_of[state] = obs
                else:
                    obs_of[state] = state
                for lab in labs:
                    labels.setdefault(lab, set()).add(state)
                action = None
                actions_here = set()
            elif line.startswith("action ") or line == "action":
                flush()
                err.line = lineno
                if state is None:
                    raise err("an action line before the first state line (expected `state N ...`)")
                action = self.action_name(line[7:])
                if action in actions_here:
                    raise err(
                        f"state {state} has two actions named {action!r}; pomsat needs distinct action names in a "
                        "state (export a canonic POMDP with choice labels)"
                    )
                actions_here.add(action)
                has_action.add(state)
                choices += 1
                choice_line = lineno
            else:
                succ, sep, prob = line.partition(":")
                if not sep:
                    err.line = lineno
                    raise err(f"expected `state N ...`, `action NAME` or `SUCCESSOR : PROBABILITY`, got {line[:60]!r}")
                if action is None:
                    err.line = lineno
                    raise err("a transition line before any action line (expected `action NAME` first)")
                succ = succ.strip()
                prob = prob.strip()
                if prob.startswith("$"):
                    if prob[1:] not in placeholders:
                        err.line = lineno
                        raise err(f"unknown placeholder {prob} (none of that name under @placeholders)")
                    prob = placeholders[prob[1:]]
                if not succ.isdigit():
                    err.line = lineno
                    raise err(f"expected a successor state number before ':', got {succ!r}")
                if len(succ) > 1 and succ[0] == "0":
                    succ = str(int(succ))  # names are the plain numbers
                value = probs.get(prob)
                if value is None:  # probability texts repeat a lot: parse each once
                    value = probs[prob] = self.probability(prob, lineno)
                row[succ] = value
                entries.append((succ, value, lineno))
        flush()

        err.line = None
        if len(state_line) != n:
            missing = next(s for s in names if s not in state_line)
            raise err(f"@nr_states is {n} but {len(state_line)} states are listed (state {missing} is missing)")
        if self.nr_choices is not None and self.nr_choices != choices:
            raise err(f"@nr_choices is {self.nr_choices} but {choices} actions are listed")

        init = sorted((s for s in labels.get("init", ())), key=int)
        if not init:
            raise err("no state carries the label init (expected the initial state(s) to be labelled init)")
        b.set_initial({s: Fraction(1, len(init)) for s in init}, state_line[init[0]])

        if not targets:
            raise err(
                "the target set is empty: DRN files carry no targets; use --target label:NAME "
                f"(labels in this file: {', '.join(sorted(labels)) or 'none'})"
            )
        chosen_t, chosen_a = apply_specs(b, targets, avoid, labels, obs_of, self.path)
        for s in names:
            if s not in has_action and s not in chosen_t and s not in chosen_a and not b.has_acceptance:
                raise err(f"state {s} is neither a target nor an avoid state but has no action", state_line[s])
        return b.build()

    def state_line(self, rest: str, pomdp: bool) -> tuple[str, str, list[str]]:
        err = self.err
        num, _, rest = rest.strip().partition(" ")
        if not num.isdigit():
            raise err(f"expected a state number after `state`, got {num!r}")
        state = str(int(num))
        obs: str | None = None
        rest = rest.lstrip()
        while rest[:1] in ("{", "["):
            close = "}" if rest[0] == "{" else "]"
            end = rest.find(close)
            if end < 0:
                raise err(f"state {state}: missing {close!r}")
            if rest[0] == "{":
                obs = rest[1:end].strip()
                if not obs:
                    raise err(f"state {state}: empty observation {{}}")
            rest = rest[end + 1 :].lstrip()
        if pomdp and obs is None:
            raise err(f"state {state}: expected an observation {{N}} after the state number (@type is POMDP)")
        if not pomdp and obs is not None:
            raise err(f"state {state}: an observation {{{obs}}} in an MDP (expected @type: POMDP)")
        return state, obs or state, _split_labels(rest, err) if rest else []

    def probability(self, text: str, lineno: int) -> Fraction | float:
        try:
            return parse_probability(text)
        except (ValueError, ZeroDivisionError) as exc:
            raise self.err(f"expected a probability (a decimal or p/q in [0, 1]), got {text[:60]!r}{why_not(exc)}",
                           lineno) from None

    def action_name(self, rest: str) -> str:
        rest = rest.strip()
        if not rest:
            raise self.err("expected an action name after `action`")
        if rest[0] == "[":
            raise self.err("expected an action name before the reward vector")
        name = rest.split(None, 1)[0]
        return name


class _PushBack:
    """An iterator over (line number, text) pairs that can take one pair back."""

    def __init__(self, it: Iterable[tuple[int, str]]) -> None:
        self._it = iter(it)
        self._back: list[tuple[int, str]] = []

    def __iter__(self) -> "_PushBack":
        return self

    def __next__(self) -> tuple[int, str]:
        if self._back:
            return self._back.pop()
        return next(self._it)

    def push(self, item: tuple[int, str]) -> None:
        self._back.append(item)
