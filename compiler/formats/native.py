"""Reader of pomsat's native YAML/JSON model format (docs/interfaces.md).

It exists so that a model written by hand (or by ``pomsat generate``) is checked with messages that
name the line of the offending entry. PyYAML's composed nodes carry line numbers, so the file is
composed (not loaded) and turned into plain data plus a parallel tree of lines. ``.json`` files go
through the same YAML loader (YAML is a superset of JSON) so they get lines too. Composing is slow
(a 10 MB model took 23 s), so a file is first read on a fast path without lines (the ``json``
module, or the C YAML loader) and composed only when there is something to report.

The format::

    name: m3                      # optional
    states: [s0, V, U, G]
    actions: [a, b]
    initial: s0                   # or {s0: 1/2, s1: 1/2}
    targets: [G]
    avoid: []                     # optional
    observations: {s0: o0, ...}   # optional; omitted: every state its own observation
    labels: {goal: [G]}           # optional; for --target label:NAME
    transitions:                  # state -> action -> successor -> probability (number or "p/q")
      s0: {a: {V: 1}, b: {U: 1}}

``--target``/``--avoid`` specs replace ``targets``/``avoid`` (see :mod:`pomsat.compiler.targets`).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping as _MappingABC
from typing import Any, Callable, Iterator, Mapping, Sequence

import yaml

from pomsat.compiler.formats.yaml_limits import check_depth, check_expansion
from pomsat.compiler.errors import ModelError
from pomsat.compiler.model import ExactDecimal, Pomdp, PomdpBuilder, Prob, parse_probability, why_not
from pomsat.compiler.targets import apply_specs, replaces

#: Lines of a composed document: a mapping becomes {key: (line, sub-tree)}, a sequence
#: [(line, sub-tree), ...], a scalar None. Lines are 1-based.
Lines = Any

KEYS = ("name", "states", "actions", "initial", "targets", "avoid", "observations", "labels", "transitions")
REQUIRED = {
    "states": "a list of state names",
    "actions": "a list of action names",
    "initial": "a state name or a mapping state -> probability",
    "transitions": "a mapping state -> action -> successor -> probability",
}
_MAX_DEPTH = 32  # the format nests 4 deep; deeper means a recursive alias or a wrong file

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_NUMERIC = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")
_FLOAT = "tag:yaml.org,2002:float"


def _decimal(text: str) -> ExactDecimal | str:
    """A number written with a point or an exponent, exactly (never a float: ``1e-400`` is not 0);
    the text itself when it is no decimal (YAML's ``.inf``, ``.nan``, ``1:30.5``) or too long to
    hold, so that a probability there is refused with its line and a name stays as written.

    >>> _decimal("1e-400") > 0, _decimal("1_000.5"), _decimal(".inf")
    (True, ExactDecimal('1000.5'), '.inf')
    """
    try:
        return ExactDecimal(text.replace("_", "") if "_" in text and "__" not in text else text)
    except ValueError:
        return text


def _yaml_decimal(_loader: Any, node: yaml.ScalarNode) -> ExactDecimal | str:
    """YAML's float constructor, replaced: the scalar's own text, read exactly (see :func:`_decimal`)."""
    return _decimal(node.value)


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    """Read a native ``.yaml/.yml/.json`` model file.

    A valid file is read on the fast path (:func:`fast_load`: no lines); a file with anything to
    report is read again with lines (:func:`load_text`) so the message names the offending line.
    """
    data = fast_load(_read_text(path), path, reread=True)
    if data is not None:
        try:
            return build_native(data, path, None, targets=targets, avoid=avoid, consume=True)
        except ModelError:
            pass  # read it again with lines for the message
        del data
    data, lines = load_text(_read_text(path), path)
    return build_native(data, path, lines, targets=targets, avoid=avoid)


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as fh:
            return fh.read()
    except UnicodeDecodeError as exc:
        raise ModelError(f"not a UTF-8 text file ({exc.reason})", path) from None
    except OSError as exc:
        raise ModelError(f"cannot read the model file: {exc.strerror}", path) from exc


class _Unusual(Exception):
    """The fast path met something only the line-tracking path handles (duplicate key, alias...)."""


def _pairs_unique(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        raise _Unusual("duplicate key")
    return out


#: JSON numbers with a point or an exponent are read exactly from their text (``parse_float``)
_DECODER = json.JSONDecoder(object_pairs_hook=_pairs_unique, parse_float=_decimal)
_SCAN = _DECODER.scan_once
_STRING = json.decoder.scanstring
_WS = re.compile(r"[ \t\n\r]*")
#: top-level keys whose (big) objects are decoded one member at a time, while they are read
_LAZY = ("transitions", "observations")


class _Syntax(Exception):
    """The streaming JSON reader met something it leaves to ``json.loads`` (to judge or report)."""


class _Members(_MappingABC):
    """A JSON object of a text, decoded one member at a time whenever it is iterated.

    A big model's ``transitions`` decoded whole are ten times the file's size in Python objects;
    read member by member, only one state's rows exist at a time. The members were checked once
    (syntax, duplicate keys) when the text was first read. With :meth:`from_file` the members are
    read again from the file (so the whole text need not stay in memory while they are used).
    """

    def __init__(self, text: str, start: int, count: int) -> None:
        self._text, self._start, self._count = text, start, count
        self._file: tuple[str, int] | None = None

    def from_file(self, path: str, byte_offset: int) -> None:
        """Read the members from ``path`` at ``byte_offset`` from now on, not from the text."""
        self._file = (path, byte_offset)
        self._text, self._start = "", 0

    def items(self) -> Iterator[tuple[str, Any]]:  # type: ignore[override]
        if self._file is not None:
            return _file_members(*self._file)
        return _members(self._text, self._start, None)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self.items())

    def __len__(self) -> int:
        return self._count

    def __getitem__(self, key: str) -> Any:
        for k, v in self.items():
            if k == key:
                return v
        raise KeyError(key)

    def release(self) -> None:
        """Drop the text (the members were read); iterating again finds none."""
        self._text, self._start, self._count, self._file = "{}", 0, 0, None


#: bytes read at a time by :func:`_file_members`
_CHUNK = 1 << 20


def _file_members(path: str, offset: int) -> Iterator[tuple[str, Any]]:
    """The members of the (already checked) JSON object at byte ``offset`` of ``path``, read a
    chunk at a time: a member cut by the end of the chunk is read again with the next chunk."""
    import codecs  # noqa: PLC0415  (standard library, needed only here)

    decoder = codecs.getincrementaldecoder("utf-8")()
    ws = _WS.match
    with open(path, "rb") as fh:
        fh.seek(offset)
        buf, eof = "", False

        def more(keep_from: int) -> int:
            nonlocal buf, eof
            data = fh.read(_CHUNK)
            eof = not data
            buf = buf[keep_from:] + decoder.decode(data, final=eof)
            return 0

        i = more(0)
        if not buf.startswith("{"):
            raise ModelError("the file changed while it was read", path)
        i = 1
        while True:
            start = i
            try:
                i = ws(buf, i).end()
                if buf.startswith("}", i):
                    return
                if buf.startswith(",", i):
                    i = ws(buf, i + 1).end()
                key, i = _STRING(buf, i + 1)
                i = ws(buf, i).end()
                if not buf.startswith(":", i):
                    raise _Syntax(i)
                value, i = _SCAN(buf, ws(buf, i + 1).end())
                j = ws(buf, i).end()
                if not (buf.startswith(",", j) or buf.startswith("}", j)):
                    raise _Syntax(j)  # at the end of the chunk: cut
            except (_Syntax, StopIteration, ValueError):
                if eof:
                    raise ModelError("the file changed while it was read", path) from None
                i = more(start)
                continue
            yield key, value


def _scan(text: str, i: int) -> tuple[Any, int]:
    """The JSON value at ``text[i]`` and the position after it."""
    try:
        return _SCAN(text, i)
    except StopIteration as exc:
        raise _Syntax(exc.value) from None


def _members(text: str, i: int, seen: set[str] | None,
             value_at: Callable[[str, int], tuple[Any, int]] | None = None) -> Iterator[tuple[str, Any]]:
    """(key, value) of the object at ``text[i] == "{"``; with ``seen``, keys are checked to be
    distinct. ``value_at(key, position)`` reads a value (default: decodes it). The position after
    the object is the generator's return value."""
    ws = _WS.match
    i = ws(text, i + 1).end()
    if text.startswith("}", i):
        return i + 1
    while True:
        if not text.startswith('"', i):
            raise _Syntax(i)
        key, i = _STRING(text, i + 1)
        i = ws(text, i).end()
        if not text.startswith(":", i):
            raise _Syntax(i)
        if seen is not None:
            if key in seen:
                raise _Unusual("duplicate key")
            seen.add(key)
        value, i = (value_at or _scan_at(text))(key, ws(text, i + 1).end())
        yield key, value
        i = ws(text, i).end()
        if text.startswith(",", i):
            i = ws(text, i + 1).end()
            continue
        if text.startswith("}", i):
            return i + 1
        raise _Syntax(i)


def _scan_at(text: str) -> Callable[[str, int], tuple[Any, int]]:
    return lambda _key, i: _scan(text, i)


def _walk(walk: Iterator[tuple[str, Any]], into: dict[str, Any] | None = None) -> int:
    """Run a :func:`_members` walk to its end (its members into ``into``); the position after."""
    while True:
        try:
            key, value = next(walk)
        except StopIteration as stop:
            return stop.value
        if into is not None:
            into[key] = value


def _skip(text: str, i: int) -> tuple[int, int]:
    """Check the object at ``text[i]`` member by member: (members, position after it)."""
    seen: set[str] = set()
    end = _walk(_members(text, i, seen))
    return len(seen), end


def _json_load(text: str, path: str | None = None) -> Any:
    """``json.loads`` of a model text, except that the big top-level objects stay undecoded
    (:class:`_Members`); anything unusual is left to ``json.loads`` itself.

    >>> d = _json_load('{"states": ["a"], "transitions": {"a": {"go": {"a": 1}}}}')
    >>> d["states"], dict(d["transitions"].items())
    (['a'], {'a': {'go': {'a': 1}}})
    """
    try:
        i = _WS.match(text).end()
        if not text.startswith("{", i):
            raise _Syntax(i)
        data: dict[str, Any] = {}
        end = _top_level(text, i, data)
        if _WS.match(text, end).end() != len(text):
            raise _Syntax(end)
        if path is not None:  # read the big objects from the file again: the text can go
            ascii_only = text.isascii()
            for value in data.values():
                if isinstance(value, _Members):
                    at = value._start if ascii_only else len(text[:value._start].encode("utf-8"))
                    value.from_file(path, at)
        return data
    except (_Syntax, ValueError, RecursionError):
        return json.loads(text, object_pairs_hook=_pairs_unique, parse_float=_decimal)


def _top_level(text: str, i: int, data: dict[str, Any]) -> int:
    """Fill ``data`` with the top-level object at ``text[i]``; returns the position after it."""

    def value_at(key: str, j: int) -> tuple[Any, int]:
        if key in _LAZY and text.startswith("{", j):
            count, end = _skip(text, j)
            return _Members(text, j, count), end
        return _scan(text, j)

    return _walk(_members(text, i, set(), value_at), data)


class _FastYamlLoader(_Loader):  # type: ignore[misc, valid-type]
    """The C loader resolving only numbers and null, like :func:`_convert`; keys stay as written."""

    yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if tag in _NUMERIC or tag == "tag:yaml.org,2002:null"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    yaml_constructors = dict(yaml.SafeLoader.yaml_constructors)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode) or knode.value in out:
                raise _Unusual("a key that is not a name, or a duplicate key")
            out[knode.value] = self.construct_object(vnode, deep=True)
        return out


def _scalar_as_written(loader: yaml.BaseLoader, node: yaml.Node) -> str:
    if not isinstance(node, yaml.ScalarNode):
        raise _Unusual("a collection with an explicit tag")
    return node.value


for _tag in ("bool", "timestamp", "binary", "value", "merge"):
    _FastYamlLoader.yaml_constructors["tag:yaml.org,2002:" + _tag] = _scalar_as_written
for _tag in ("set", "omap", "pairs"):
    _FastYamlLoader.yaml_constructors.pop("tag:yaml.org,2002:" + _tag, None)
_FastYamlLoader.yaml_constructors["tag:yaml.org,2002:map"] = lambda loader, node: loader.construct_mapping(node)
_FastYamlLoader.yaml_constructors[_FLOAT] = _yaml_decimal
_FastYamlLoader.yaml_constructors[None] = lambda loader, node: (_ for _ in ()).throw(_Unusual("unknown tag"))


def _may_alias(text: str) -> bool:
    """Whether YAML text may hold anchors or aliases; those go the line-tracking (guarded) path."""
    return "&" in text or "*" in text


def fast_load(text: str, path: str | None, reread: bool = False) -> Any | None:
    """Plain data of a ``.json`` (json module) or YAML (C loader) text, or None when the text needs
    the line-tracking path: not parseable, duplicate keys, anchors/aliases, unusual tags.

    >>> fast_load('{"states": ["a"], "initial": "a"}', "m.json")
    {'states': ['a'], 'initial': 'a'}
    >>> fast_load("states: [a, yes, 007]\\ninitial: {a: 1/2}", "m.yaml")
    {'states': ['a', 'yes', 7], 'initial': {'a': '1/2'}}
    >>> fast_load('{"a": 1, "a": 2}', "m.json") is None
    True

    ``reread``: ``text`` is the content of the file ``path``; the big objects of a JSON file are read
    from it again, member by member, when used, so the caller may drop the text.
    """
    is_json = path is not None and os.path.splitext(path)[1].lower() == ".json"
    try:
        if is_json:
            return _json_load(text, path if reread else None)
        if _may_alias(text):
            return None
        check_depth(text, path)  # the C loader would crash on a deep file
        return yaml.load(text, Loader=_FastYamlLoader)  # noqa: S506 - a safe loader
    except (_Unusual, ValueError, yaml.YAMLError, RecursionError):
        return None


def from_dict(data: Mapping[str, Any], path: str | None = None) -> Pomdp:
    """A POMDP from the native format's data, built in code (no file, so no line numbers).

    ``path`` only names the model in error messages.

    >>> p = from_dict({"states": ["s", "G"], "actions": ["go"], "initial": "s", "targets": ["G"],
    ...                "transitions": {"s": {"go": {"G": 1}}}})
    >>> p.num_states, p.state_names[min(p.targets)]
    (2, 'G')
    """
    return build_native(data, path=path, lines=None)


def load_text(text: str, path: str | None) -> tuple[Any, Lines]:
    """Parse YAML (or JSON) text into plain data and its tree of lines."""
    is_json = path is not None and os.path.splitext(path)[1].lower() == ".json"
    if is_json:
        # JSON allows tabs only as whitespace (inside strings they must be escaped), but YAML
        # rejects tabs as indentation: spaces are equivalent.
        text = text.replace("\t", " ")
    check_depth(text, path)  # before the loader recurses into it (the C loader would crash)
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        if is_json:
            _raise_json_error(text, path)
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        raise ModelError(f"not valid YAML: {problem}", path, mark.line + 1 if mark else None) from None
    if node is None:
        raise ModelError("the file is empty (expected a mapping with keys " + ", ".join(REQUIRED) + ")", path, 1)
    check_expansion(node, text, path)  # a "billion laughs" file is refused before it is walked
    return _convert(node, path, 0)


def _raise_json_error(text: str, path: str | None) -> None:
    try:
        json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelError(f"not valid JSON: {exc.msg}", path, exc.lineno) from None
    raise ModelError("valid JSON, but not readable as YAML (unusual escapes?)", path)


def _convert(node: yaml.Node, path: str | None, depth: int) -> tuple[Any, Lines]:
    if depth > _MAX_DEPTH:
        raise ModelError("the document nests too deeply (a recursive alias?)", path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        data: dict[str, Any] = {}
        lines: dict[str, tuple[int, Lines]] = {}
        for knode, vnode in node.value:
            line = knode.start_mark.line + 1
            if not isinstance(knode, yaml.ScalarNode):
                raise ModelError("expected a name as mapping key, got a list or mapping", path, line)
            key = knode.value
            if key in data:
                first = lines[key][0]
                raise ModelError(f"duplicate key {key!r} (first given on line {first})", path, line)
            value, sub = _convert(vnode, path, depth + 1)
            data[key] = value
            lines[key] = (line, sub)
        return data, lines
    if isinstance(node, yaml.SequenceNode):
        items, item_lines = [], []
        for child in node.value:
            value, sub = _convert(child, path, depth + 1)
            items.append(value)
            item_lines.append((child.start_mark.line + 1, sub))
        return items, item_lines
    if node.tag == _FLOAT:
        return _decimal(node.value), None
    if node.tag in _NUMERIC:
        return _CONSTRUCTOR.yaml_constructors[node.tag](_CONSTRUCTOR, node), None
    if node.tag == "tag:yaml.org,2002:null":
        return None, None
    # names stay as written: `yes`, `on` or `2001-01-01` are names here, not booleans or dates
    return node.value, None


# -- building ---------------------------------------------------------------------------------
def _line(lines: Lines, key: Any) -> int | None:
    if isinstance(lines, dict):
        entry = lines.get(str(key))
        return entry[0] if entry else None
    if isinstance(lines, list) and isinstance(key, int) and key < len(lines):
        return lines[key][0]
    return None


def _sub(lines: Lines, key: Any) -> Lines:
    if isinstance(lines, dict):
        entry = lines.get(str(key))
        return entry[1] if entry else None
    if isinstance(lines, list) and isinstance(key, int) and key < len(lines):
        return lines[key][1]
    return None


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return f"{value!r}"


def _is_scalar(value: Any) -> bool:
    return value is not None and not isinstance(value, (Mapping, list, tuple, set))


def build_native(
    data: Any,
    path: str | None,
    lines: Lines,
    *,
    targets: Sequence[str] = (),
    avoid: Sequence[str] = (),
    consume: bool = False,
) -> Pomdp:
    """Validate the native format's data (``lines`` from :func:`load_text`, or None) into a Pomdp.

    ``consume``: empty ``data``'s transition rows while reading them (less peak memory; for data
    nobody else holds).
    """
    b = _NativeBuilder(path, lines, consume)
    return b.build(data, targets, avoid)


class _NativeBuilder:
    def __init__(self, path: str | None, lines: Lines, consume: bool = False) -> None:
        self.path = path
        self.lines = lines
        self.consume = consume

    def err(self, message: str, line: int | None) -> ModelError:
        return ModelError(message, self.path, line)

    def names(self, value: Any, key: str, line: int | None, sub: Lines, what: str) -> list[tuple[str, int | None]]:
        """A list of names with their lines, or an error saying a list of ``what`` was expected."""
        if not isinstance(value, (list, tuple)):
            raise self.err(f"{key}: expected a list of {what}, got {_kind(value)}", line)
        out = []
        for i, item in enumerate(value):
            item_line = _line(sub, i) or line
            if not _is_scalar(item):
                raise self.err(f"{key}: expected a list of {what}, but entry {i + 1} is {_kind(item)}", item_line)
            out.append((str(item), item_line))
        return out

    def build(self, data: Any, targets: Sequence[str], avoid: Sequence[str]) -> Pomdp:
        top = self.lines
        if not isinstance(data, Mapping):
            raise self.err(
                f"expected a mapping with keys {', '.join(REQUIRED)} (and optionally targets, avoid, observations, "
                f"labels, name) at the top level, got {_kind(data)}",
                1 if top is not None else None,
            )
        for key in data:
            if key not in KEYS:
                raise self.err(f"unknown key {key!r} (expected one of: {', '.join(KEYS)})", _line(top, key))
        for key, what in REQUIRED.items():
            if key not in data:
                raise self.err(f"missing key {key!r} ({what})", 1 if top is not None else None)
        if "targets" not in data and not replaces(targets):
            raise self.err("missing key 'targets' (a list of target states; or give --target SPEC)", 1 if top is not None else None)

        name = data.get("name")
        if name is not None and not _is_scalar(name):
            raise self.err(f"name: expected a name, got {_kind(name)}", _line(top, "name"))
        b = PomdpBuilder(self.path, str(name) if name is not None else _default_name(self.path))

        states = data["states"]
        if top is None and type(states) is list and states and all(type(x) is str for x in states):
            b.declare_states(states)  # no lines to keep: the names as they are (a big model has many)
            state_names: list[str] = states
        else:
            state_list = self.names(states, "states", _line(top, "states"), _sub(top, "states"), "state names")
            if not state_list:
                raise self.err("states: expected a non-empty list of state names", _line(top, "states"))
            for s, line in state_list:
                b.declare_states([s], line)
            state_names = [s for s, _ in state_list]
        action_list = self.names(data["actions"], "actions", _line(top, "actions"), _sub(top, "actions"), "action names")
        for a, line in action_list:
            b.declare_actions([a], line)

        need_obs_of = bool(targets) or bool(avoid)  # only a spec selects by observation
        obs_of = self.observations(b, data.get("observations"), state_names, need_obs_of)
        self.initial(b, data["initial"])
        self.transitions(b, data["transitions"])
        if self.consume:
            for key in _LAZY:
                if isinstance(data.get(key), _Members):
                    data[key].release()  # the file's text is no longer needed
        labels = self.labels(b, data.get("labels"))

        if not replaces(targets):
            self.add_states(b, data.get("targets"), "targets", b.add_target)
        if not replaces(avoid):
            self.add_states(b, data.get("avoid"), "avoid", b.add_avoid)
        apply_specs(b, targets, avoid, labels, obs_of, self.path)
        return b.build()

    def add_states(self, b: PomdpBuilder, value: Any, key: str, add: Any) -> None:
        if value is None:
            return
        top = self.lines
        for s, line in self.names(value, key, _line(top, key), _sub(top, key), "state names"):
            add(s, line)

    def observations(self, b: PomdpBuilder, value: Any, states: list[str], need_map: bool = True) -> dict[str, str] | None:
        """Give the builder each state's observation; the map state -> observation name is
        returned when ``need_map`` (without lines a missing observation is the builder's error)."""
        if value is None:
            return {s: s for s in states} if need_map else None
        line = _line(self.lines, "observations")
        sub = _sub(self.lines, "observations")
        if not isinstance(value, Mapping):
            raise self.err(f"observations: expected a mapping state -> observation name, got {_kind(value)}", line)
        if sub is None and not need_map:  # no lines: the builder reports a missing observation
            for s, z in value.items():
                if not _is_scalar(z):
                    raise self.err(f"observations: expected an observation name for state {s!r}, got {_kind(z)}", line)
                b.set_observation(str(s), str(z))
            return None
        obs_of: dict[str, str] = {}
        for s, z in value.items():
            entry_line = _line(sub, s) or line
            if not _is_scalar(z):
                raise self.err(f"observations: expected an observation name for state {s!r}, got {_kind(z)}", entry_line)
            b.set_observation(str(s), str(z), entry_line)
            obs_of[str(s)] = str(z)
        missing = [s for s in states if s not in obs_of]
        if missing:
            more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
            raise self.err(f"observations: state {missing[0]!r}{more} has no observation", line)
        return obs_of

    def initial(self, b: PomdpBuilder, value: Any) -> None:
        line = _line(self.lines, "initial")
        if _is_scalar(value):
            b.set_initial({str(value): 1}, line)
            return
        if not isinstance(value, Mapping) or not value:
            raise self.err(f"initial: expected a state name or a mapping state -> probability, got {_kind(value)}", line)
        sub = _sub(self.lines, "initial")
        dist: dict[str, Any] = {}
        for s, p in value.items():
            entry_line = _line(sub, s) or line
            b.state(str(s), entry_line)  # unknown names are reported on their own line
            if not _is_scalar(p):
                raise self.err(f"initial: expected a probability for state {s!r}, got {_kind(p)}", entry_line)
            dist[str(s)] = self.probability(p, entry_line)
        b.set_initial(dist, line)

    def transitions(self, b: PomdpBuilder, value: Any, with_lines: bool = True) -> None:
        line = _line(self.lines, "transitions")
        sub = _sub(self.lines, "transitions")
        if not with_lines:
            sub = {}  # the entry-by-entry checks, lines unknown
        if not isinstance(value, Mapping):
            raise self.err(
                f"transitions: expected a mapping state -> action -> successor -> probability, got {_kind(value)}", line
            )
        if sub is None:  # no lines: whole rows at once, anything else entry by entry
            for s, actions in value.items():
                name = str(s)
                if type(actions) is not dict or not actions:
                    self.transitions(b, {s: actions}, with_lines=False)
                    continue
                rest: dict[Any, Any] | None = None  # the rows that need the checks below
                for a, row in actions.items():
                    if not (type(row) is dict and b.try_add_row(name, str(a), row)):
                        rest = rest if rest is not None else {}
                        rest[a] = row
                if rest is not None:
                    self.transitions(b, {s: rest}, with_lines=False)
                if self.consume:
                    actions.clear()  # the rows are in the builder now: free them as we go
            return
        for s, actions in value.items():
            s_line = _line(sub, s) or line
            s_sub = _sub(sub, s)
            b.state(str(s), s_line)
            if actions is None:
                continue  # a state with no enabled action
            if not isinstance(actions, Mapping):
                raise self.err(
                    f"transitions of state {s!r}: expected a mapping action -> successor -> probability, got {_kind(actions)}",
                    s_line,
                )
            for a, row in actions.items():
                a_line = _line(s_sub, a) or s_line
                a_sub = _sub(s_sub, a)
                b.enable_action(str(s), str(a), a_line)
                if not isinstance(row, Mapping):
                    raise self.err(
                        f"transitions of state {s!r}, action {a!r}: expected a mapping successor -> probability, "
                        f"got {_kind(row)}",
                        a_line,
                    )
                for t, p in row.items():
                    t_line = _line(a_sub, t) or a_line
                    if not _is_scalar(p):
                        raise self.err(
                            f"transitions of state {s!r}, action {a!r}: expected a probability for successor {t!r}, "
                            f"got {_kind(p)}",
                            t_line,
                        )
                    b.add_transition(str(s), str(a), str(t), self.probability(p, t_line), t_line)

    def probability(self, value: Any, line: int | None) -> Prob:
        try:
            return parse_probability(value)
        except (ValueError, ZeroDivisionError, TypeError) as exc:
            shown = repr(value) if len(str(value)) <= 60 else repr(str(value)[:60] + "...")
            raise self.err(f"expected a probability (a number or p/q in [0, 1]), got {shown}{why_not(exc)}",
                           line) from None

    def labels(self, b: PomdpBuilder, value: Any) -> dict[str, set[str]] | None:
        if value is None:
            return None
        line = _line(self.lines, "labels")
        sub = _sub(self.lines, "labels")
        if not isinstance(value, Mapping):
            raise self.err(f"labels: expected a mapping label -> list of states, got {_kind(value)}", line)
        out: dict[str, set[str]] = {}
        for label, states in value.items():
            l_line = _line(sub, label) or line
            members = self.names(states, f"labels: {label}", l_line, _sub(sub, label), "state names")
            for s, s_line in members:
                b.state(s, s_line)
            out[str(label)] = {s for s, _ in members}
        return out


def _default_name(path: str | None) -> str:
    if path is None:
        return "model"
    return os.path.splitext(os.path.basename(path))[0]
