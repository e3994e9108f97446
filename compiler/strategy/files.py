"""Strategy files: the one place a strategy is written to and read from YAML or JSON.

A strategy file holds :meth:`Strategy.to_named <pomsat.compiler.strategy.classes.Strategy.to_named>`'s
mapping (the model's own names): ``pomsat solve --strategy-out`` and ``pomsat decode
--strategy-out`` write it, ``pomsat verify`` reads it back. Written by a command, it is stamped with the model's name and
fingerprint (``model:``), and read back only for a model with that fingerprint. A name ending in ``.json`` means JSON,
anything else YAML. Any problem reading one is a :class:`~pomsat.compiler.errors.ModelError` naming
the file (and line); a file that cannot be written is a :class:`~pomsat.compiler.errors.UsageError`.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping

import yaml

from pomsat.compiler.formats import yaml_limits
from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.files import write_atomic
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import Strategy


def _is_json(path: str | os.PathLike[str]) -> bool:
    return os.fspath(path).lower().endswith(".json")


def dump_strategy(named: Mapping[str, Any], as_json: bool = False) -> str:
    """A named strategy as the text of a strategy file (YAML, keys in order; or indented JSON).

    >>> print(dump_strategy({"class": {"kind": "memoryless"}, "actions": {"m0": {"o": ["go"]}}}).rstrip())
    class:
      kind: memoryless
    actions:
      m0:
        o:
        - go
    """
    return json.dumps(named, indent=2) if as_json else yaml.safe_dump(dict(named), sort_keys=False)


def with_model(named: Mapping[str, Any], pomdp: Pomdp) -> dict[str, Any]:
    """The named strategy stamped with the model it was made for (name, fingerprint).

    :func:`read_strategy` refuses a stamped strategy for a model with another fingerprint.
    """
    return {"model": {"name": pomdp.name, "fingerprint": pomdp.fingerprint()},
            **{k: v for k, v in named.items() if k != "model"}}


def write_strategy(path: str | os.PathLike[str], named: Mapping[str, Any], pomdp: Pomdp | None = None) -> None:
    """Write a named strategy to ``path`` (JSON for ``.json``, else YAML), stamped with ``pomdp``'s fingerprint."""
    if pomdp is not None:
        named = with_model(named, pomdp)
    try:
        write_atomic(path, dump_strategy(named, _is_json(path)), make_parents=False)
    except OSError as exc:
        raise UsageError(f"{os.fspath(path)}: cannot write the strategy: {exc.strerror or exc}") from None


def read_strategy(path: str | os.PathLike[str], pomdp: Pomdp) -> Strategy:
    """Read a strategy file written for ``pomdp``; any problem with it is a :class:`ModelError`.

    >>> import os, tempfile
    >>> from pomsat.compiler.formats.native import from_dict
    >>> from pomsat.compiler.strategy.classes import StrategyClass
    >>> m = from_dict({"states": ["s", "G"], "actions": ["go"], "initial": "s", "targets": ["G"],
    ...                "transitions": {"s": {"go": {"G": 1}}}})
    >>> named = {"class": {"kind": "memoryless"}, "actions": {"m0": {"s": ["go"]}}}
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_strategy(os.path.join(tmp, "s.json"), named)
    ...     read_strategy(os.path.join(tmp, "s.json"), m).to_named(m) == {**named, "class": StrategyClass().as_dict(),
    ...                                                                  "initial_memory": "m0"}
    True
    """
    where = os.fspath(path)
    try:
        with open(where, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as exc:
        raise ModelError(f"cannot read strategy file: {exc.strerror or exc}", where) from None
    try:
        data = json.loads(text) if _is_json(where) else yaml_limits.safe_load(text, where)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        line = getattr(exc, "lineno", None)
        mark = getattr(exc, "problem_mark", None)
        if line is None and mark is not None:
            line = mark.line + 1
        raise ModelError(f"not valid {'JSON' if _is_json(where) else 'YAML'}: {exc}", where, line) from None
    except RecursionError:  # JSON nested thousands deep (YAML is refused by its nesting check)
        raise ModelError(f"the document nests deeper than {yaml_limits.MAX_NESTING} levels (lists or mappings "
                         "within each other); a strategy file nests a few", where) from None
    if not isinstance(data, dict):
        raise ModelError("a strategy file must hold a mapping with 'class' and 'actions'", where)
    stamp = data.get("model")
    if stamp is not None:
        if not isinstance(stamp, dict) or not isinstance(stamp.get("fingerprint"), str):
            raise ModelError("'model' must be a mapping with the model's 'fingerprint'", where)
        if stamp["fingerprint"] != pomdp.fingerprint():
            raise ModelError(f"the strategy was written for model {stamp.get('name')!r} with fingerprint "
                             f"{stamp['fingerprint']}, not for this one ({pomdp.name!r}, fingerprint "
                             f"{pomdp.fingerprint()})", where)
    try:
        return Strategy.from_named(data, pomdp, path=where)
    except ValueError as exc:
        raise ModelError(f"malformed strategy: {exc}", where) from None
