"""Reader of PRISM models (``.prism``/``.nm``) through the optional ``stormpy`` extra, in process.

PRISM is a language, not a format: only Storm can build the state space. So this reader asks
stormpy to build the model and then reads Storm's sparse model directly (no temporary file, so
every message names the user's file): states are named by their variable valuations
(``x=1&y=2``), observations by the valuations of the ``observables`` (``o=3``), actions by the
command's action label. A command without a label (``[]``) is named after its line,
``line20``: Storm takes the choices of unlabelled commands for one action exactly when they come
from one command, so the name means the same action in every state of one observation.

Options a Storm user knows:

``constants``
    ``"N=6,RADIUS=2"`` for the constants the file leaves undefined (Storm's ``--constants``).
``prop``
    a reachability property as Storm takes it, ``Pmax=? [!"bad" U "goal"]``, ``P>=1 [F goal]``
    or a bare path formula ``F "goal"`` / ``"notbad" U "goal"``; state formulas may be labels,
    expressions and formulas of the file. The target set is the right-hand side's states, the
    avoid set the states satisfying neither side; both sets are computed by Storm's own model
    checker on the built model.

Targets may instead come from labels (``--target label:goal``). Without stormpy: a UsageError
naming the extra.
"""

from __future__ import annotations

import contextlib
import re
from fractions import Fraction
from typing import Any, Iterator, Sequence

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.model import Pomdp, PomdpBuilder, parse_probability
from pomsat.compiler.targets import apply_specs, replaces

_WHERE = re.compile(r"at (\d+):(\d+)")  # Storm's parse errors say "Parsing error at LINE:COL"
_OPERATOR = re.compile(r"^\s*P\s*(max|min)?\s*(=\s*\?|[<>]=?)", re.IGNORECASE)
_QUOTED = re.compile(r'"([^"]*)"')


def _stormpy() -> Any:
    try:
        import stormpy  # noqa: PLC0415  (optional: stormpy, the prism extra)
        import stormpy.pomdp  # noqa: F401,PLC0415  (make_canonic lives here)
    except ImportError:
        raise UsageError("reading PRISM models needs stormpy: pip install stormpy "
                         "(or, in a clone of pomsat, pip install '.[prism]')") from None
    return stormpy


@contextlib.contextmanager
def _quiet(stormpy: Any) -> Iterator[None]:
    """Storm logs its own ``ERROR (...)`` lines on stderr before raising; pomsat reports the
    error itself, once, so Storm's logger is turned off for the duration of a call."""
    dev = stormpy.developer
    before = dev.get_log_level()
    dev.set_log_level(dev.LogLevel.OFF)
    try:
        yield
    finally:
        dev.set_log_level(before)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    for prefix in ("WrongFormatException: ", "InvalidArgumentException: ", "InvalidOperationException: "):
        text = text.replace(prefix, "")
    return text.splitlines()[0] if text else type(exc).__name__


def command_lines(text: str) -> list[list[int]]:
    """Per module in file order, the line of each command (``[label] guard -> updates;``).

    A renamed module (``module m2 = m1 [...] endmodule``) repeats the lines of its base module.

    >>> command_lines("mdp\\nmodule m\\n x : [0..1];\\n [a] x=0 -> (x'=1);\\n\\n [] x=1 -> true;\\nendmodule")
    [[4, 6]]
    """
    clean = re.sub(r"//[^\n]*", lambda m: " " * len(m.group(0)), text)
    out: list[list[int]] = []
    by_name: dict[str, list[int]] = {}
    for m in re.finditer(r"\bmodule\s+(\w+)(\s*=\s*(\w+))?(.*?)\bendmodule\b", clean, re.DOTALL):
        if m.group(3):
            lines = list(by_name.get(m.group(3), []))
        else:
            lines = []
            body_start = m.start(4)
            pos = 0
            body = m.group(4)
            for stmt in body.split(";"):
                stripped = stmt.lstrip()
                if stripped.startswith("["):
                    offset = body_start + pos + (len(stmt) - len(stripped))
                    lines.append(clean.count("\n", 0, offset) + 1)
                pos += len(stmt) + 1
        by_name[m.group(1)] = lines
        out.append(lines)
    return out


def _valuation_name(valuations: Any, entity: int) -> str:
    """``x=1&y=2`` (Storm writes booleans as ``b`` / ``!b``), in the file's variable order, from
    Storm's valuation text ``[x=1\t& y=2]``."""
    text = str(valuations.to_string(entity, pretty=True)).strip().strip("[]")
    parts = [p.strip().replace(" ", "") for p in text.split("&")]
    return "&".join(p for p in parts if p) or str(entity)


def _observation_names(model: Any, named: Sequence[tuple[str, set[int]]] = ()) -> list[str]:
    """``o=3`` from the valuations of the ``observables``; for ``observable "can_u" = expr``
    declarations ``can_u&!can_r`` from the states where each expression holds (stormpy 2.0's
    valuations of those are wrong: the same few for every observation); Storm's own observation
    numbers (``obs3``) when neither tells the observations apart."""
    count = model.nr_observations
    if model.has_observation_valuations():
        ov = model.observation_valuations
        names = [_valuation_name(ov, z) for z in range(count)]
        if len(set(names)) == count:
            return names
    if named:
        first: dict[int, int] = {}
        for s in range(model.nr_states):
            first.setdefault(model.get_observation(s), s)
        if len(first) == count:
            names = ["&".join(n if first[z] in holds else f"!{n}" for n, holds in named) for z in range(count)]
            if len(set(names)) == count:
                return names
    return [f"obs{z}" for z in range(count)]


def _probability(value: Any) -> Fraction:
    """Storm's exact (rational) value, exactly: ``1/3``, or a decimal text read as one (never a float)."""
    text = str(value)
    try:
        return Fraction(text)
    except (ValueError, ZeroDivisionError):
        return parse_probability(text)


class _PrismRead:
    """One reading: the program, its options, and where in the user's file things are."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.stormpy = _stormpy()
        with open(path, encoding="utf-8") as fh:
            self.text = fh.read()

    def error(self, message: str, line: int | None = None) -> ModelError:
        return ModelError(message, self.path, line)

    def keyword_line(self, word: str, rest: str = "") -> int | None:
        """The first line that starts with ``word`` (a regex), followed on that line by ``rest``."""
        m = re.search(rf"^[ \t]*{word}\b{rest}", self.text, re.MULTILINE)
        return self.text.count("\n", 0, m.start()) + 1 if m else None

    def named_observables(self, program: Any) -> list[tuple[str, Any]]:
        """``observable "NAME" = EXPR;`` declarations as (NAME, state formula), parsed by Storm."""
        clean = re.sub(r"//[^\n]*", "", self.text)
        found = re.findall(r'\bobservable\s+"([^"]+)"\s*=\s*([^;]+);', clean)
        out = []
        for name, expr in found:
            try:
                with _quiet(self.stormpy):
                    prop = self.stormpy.parse_properties(f"Pmax=? [F ({expr})]", program)[0]
            except RuntimeError:
                return []  # names are a convenience: Storm's numbers then
            out.append((name, prop.get_raw_formula().subformula.subformula))
        return out

    def parse(self) -> Any:
        stormpy = self.stormpy
        try:
            with _quiet(stormpy):
                return stormpy.parse_prism_program(self.path, simplify=False)
        except RuntimeError as exc:
            m = _WHERE.search(str(exc))
            raise self.error(f"PRISM: {_first_line(exc)}", int(m.group(1)) if m else None) from None

    def property(self, program: Any, prop: str) -> Any:
        stormpy = self.stormpy
        text = prop.strip()
        if not _OPERATOR.match(text):
            text = f"Pmax=? [{text}]"
        try:
            with _quiet(stormpy):
                props = stormpy.parse_properties(text, program)
        except RuntimeError as exc:
            raise UsageError(f"--prop {prop!r}: {_first_line(exc)}") from None
        if len(props) != 1:
            raise UsageError(f"--prop {prop!r}: expected one property, got {len(props)}")
        known = {label.name for label in program.labels} | {"init", "deadlock"}
        for name in _QUOTED.findall(text):
            if name not in known:
                raise UsageError(f"--prop {prop!r}: unknown label {name!r} (labels in {self.path}: "
                                 f"{', '.join(sorted(known))})")
        return props[0]

    def constants(self, program: Any, constants: str | None, prop: Any) -> tuple[Any, Any]:
        stormpy = self.stormpy
        if constants:
            try:
                with _quiet(stormpy):
                    program, props = stormpy.instantiate_constants(program, constants,
                                                                   [prop] if prop is not None else None)
            except (RuntimeError, stormpy.exceptions.StormError) as exc:
                raise UsageError(f"--const {constants!r}: {_first_line(exc)}") from None
            prop = props[0] if prop is not None else None
        undefined = [c.name for c in program.constants if not c.defined]
        if undefined:
            example = ",".join(f"{n}=..." for n in undefined)
            raise self.error(f"PRISM: undefined constants {', '.join(undefined)} (give them with --const {example})",
                             self.keyword_line("const", rf"[^;\n]*\b{re.escape(undefined[0])}\b"))
        return program, prop


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = (), *,
         constants: str | None = None, prop: str | None = None) -> Pomdp:
    """Build a PRISM POMDP/MDP/DTMC with stormpy and read Storm's model in process."""
    r = _PrismRead(path)
    stormpy = r.stormpy
    if prop is not None and replaces(targets):
        raise UsageError("give the target either with --prop or with --target, not both")
    program = r.parse()
    formula = None
    if prop is not None:
        formula = r.property(program, prop)
    program, formula = r.constants(program, constants, formula)
    path_formula = None
    if formula is not None:
        path_formula = _reachability(formula.get_raw_formula(), prop or "")

    # Built for the state formulas, not the property: Storm would make the property's target and
    # avoid states terminal and drop what lies behind them (same answer, a different model).
    state_formulas = [f for f in path_formula or () if f is not None]
    named_observables = r.named_observables(program)
    state_formulas += [f for _name, f in named_observables]
    options = stormpy.BuilderOptions(state_formulas) if state_formulas else stormpy.BuilderOptions()
    options.set_build_choice_labels()
    options.set_build_all_labels()
    options.set_build_state_valuations()
    options.set_build_choice_origins()
    is_pomdp = str(program.model_type).endswith("POMDP")
    if is_pomdp:
        options.set_build_observation_valuations()
    kind = str(program.model_type).rsplit(".", 1)[-1]
    if kind not in ("POMDP", "MDP", "DTMC"):
        raise r.error(f"PRISM: a {kind} model; pomsat reads pomdp, mdp and dtmc models", r.keyword_line(kind.lower()))
    try:
        with _quiet(stormpy):
            model = stormpy.build_model[stormpy.Rational](program, options=options)
    except (RuntimeError, stormpy.exceptions.StormError) as exc:
        raise r.error(f"Storm could not build the model: {_first_line(exc)}") from None

    lines = command_lines(r.text)
    flat: dict[int, int] = {}
    if [len(m.commands) for m in program.modules] == [len(x) for x in lines]:
        for mod, mod_lines in zip(program.modules, lines):
            for cmd, line in zip(mod.commands, mod_lines):
                flat[cmd.global_index] = line
    origins = model.choice_origins.as_prism_choice_origins() if model.has_choice_origins() else None

    def choice_line(c: int) -> int | None:
        if origins is None:
            return None
        found = [flat[i] for i in origins.get_command_set(c) if i in flat]
        return min(found) if found else None

    lines_unique = len(set(flat.values())) == len(flat)

    def unlabelled_name(c: int, index: int) -> str:
        """Storm takes choices of unlabelled commands for one action exactly when they come from
        one command (make_canonic), so the name is the command's: ``line20`` (its line in the
        file), ``command3`` (Storm's command number) or, without origins, ``choice0``."""
        if origins is None:
            return f"choice{index}"
        commands = sorted(origins.get_command_set(c))
        if lines_unique and all(i in flat for i in commands):
            return "+".join(f"line{flat[i]}" for i in commands)
        return "+".join(f"command{i}" for i in commands)

    n = model.nr_states
    sv = model.state_valuations
    names = [_valuation_name(sv, s) for s in range(n)]
    if len(set(names)) != n:
        names = [str(s) for s in range(n)]
    b = PomdpBuilder(path, name=re.sub(r"\.(prism|nm)$", "", path.rsplit("/", 1)[-1]))
    b.declare_states(names)
    obs_of: dict[str, str] = {}
    if is_pomdp:
        obs_names = _observation_names(model, [(name, _states(stormpy, model, f)) for name, f in named_observables])
        for s in range(n):
            obs_of[names[s]] = obs_names[model.get_observation(s)]
            b.set_observation(names[s], obs_of[names[s]], r.keyword_line("observables?"))

    matrix = model.transition_matrix
    labelling = model.choice_labeling if model.has_choice_labeling() else None
    actions_of: list[dict[str, int]] = []
    for s in range(n):
        here: dict[str, int] = {}
        start, end = matrix.get_row_group_start(s), matrix.get_row_group_end(s)
        for c in range(start, end):
            labels = sorted(labelling.get_labels_of_choice(c)) if labelling is not None else []
            name = "+".join(labels) if labels else unlabelled_name(c, c - start)
            if name in here:
                first, second = choice_line(here[name]), choice_line(c)
                where = f" (commands on lines {first} and {second})" if first and second else ""
                raise r.error(f"PRISM: state {names[s]} has two choices labelled [{name}]{where}; pomsat needs "
                              "one action per label in a state (give the commands distinct labels)",
                              second)
            here[name] = c
            entries = [(names[entry.column], _probability(entry.value)) for entry in matrix.get_row(c)]
            dist = dict(entries)
            if len(dist) == len(entries) and b.try_add_row(names[s], name, dist):
                continue  # one row, into the builder's arrays
            for succ, p in entries:
                b.add_transition(names[s], name, succ, p, choice_line(c))
        actions_of.append(here)

    init = sorted(int(s) for s in model.initial_states)
    b.set_initial({names[s]: Fraction(1, len(init)) for s in init})
    labels = {lab: {names[s] for s in model.labeling.get_states(lab)} for lab in model.labeling.get_labels()}
    prop_sets: set[int] = set()
    if path_formula is not None:
        left, right = path_formula
        goal = _states(stormpy, model, right)
        if not goal:
            raise UsageError(f"--prop {prop!r}: no state satisfies {right} in {path}")
        prop_sets |= goal
        for s in sorted(goal):
            b.add_target(names[s])
        if left is not None:
            stay = _states(stormpy, model, left)
            for s in range(n):
                if s not in stay and s not in goal:
                    prop_sets.add(s)
                    b.add_avoid(names[s])
    elif not targets:
        raise r.error("the target set is empty: give --target label:NAME or --prop 'Pmax=? [F \"NAME\"]' "
                      f"(labels in this file: {', '.join(sorted(set(labels) - {'init', 'deadlock'})) or 'none'})")
    chosen_t, chosen_a = apply_specs(b, targets, avoid, labels, obs_of if is_pomdp else None, path)
    if is_pomdp:
        absorbing = set(chosen_t) | set(chosen_a) | {names[s] for s in prop_sets}
        _check_observations(r, names, obs_of, actions_of, choice_line, absorbing)
    return b.build()


def _reachability(formula: Any, prop: str) -> tuple[Any, Any]:
    """(left or None, right) state formulas of a qualitative reachability property."""
    if not formula.is_probability_operator_formula:
        raise UsageError(f"--prop {prop!r}: expected a probability property P... [F goal] or P... [a U b]")
    if formula.has_optimality_type and str(formula.optimality_type).endswith("MINIMIZE"):
        raise UsageError(f"--prop {prop!r}: Pmin asks about every strategy; pomsat looks for one winning "
                         "strategy (Pmax=? or P>=1)")
    if formula.has_bound and not (str(formula.comparison_type).endswith("GEQ") and str(formula.threshold) == "1"):
        raise UsageError(f"--prop {prop!r}: pomsat decides probability 1 (P>=1 or Pmax=?), not other bounds")
    sub = formula.subformula
    if sub.is_eventually_formula:
        return None, sub.subformula
    if sub.is_until_formula and not sub.is_bounded_until_formula:
        return sub.left_subformula, sub.right_subformula
    raise UsageError(f"--prop {prop!r}: expected an unbounded reachability formula F b or a U b, got {sub}")


def _states(stormpy: Any, model: Any, state_formula: Any) -> set[int]:
    """The states satisfying a state formula, by Storm's model checker."""
    result = stormpy.model_checking(model, state_formula, force_fully_observable=True)
    truth = result.get_truth_values_vector()
    return {s for s in range(model.nr_states) if truth[s]}


def _check_observations(r: _PrismRead, names: list[str], obs_of: dict[str, str],
                        actions_of: list[dict[str, int]], choice_line: Any, absorbing: set[str]) -> None:
    """States of one observation must enable the same actions (targets and avoid states are
    absorbing and exempt); say which command differs."""
    first: dict[str, int] = {}
    for s, name in enumerate(names):
        if name in absorbing:
            continue
        z = obs_of[name]
        if z not in first:
            first[z] = s
            continue
        q = first[z]
        a, b = set(actions_of[q]), set(actions_of[s])
        if a != b:
            only_q, only_s = sorted(a - b), sorted(b - a)
            state, other, extra = (names[q], names[s], only_q) if only_q else (names[s], names[q], only_s)
            row = actions_of[q] if only_q else actions_of[s]
            line = choice_line(row[extra[0]])
            raise r.error(f"PRISM: states {names[q]} and {names[s]} share observation {z} but enable different "
                          f"actions: [{extra[0]}] is enabled in {state}, not in {other}", line)
