"""The symbol map written beside every CNF: families, name tables, class and encoding.

Small JSON (docs/encodings.md): decoding a solver's model needs only this file and the model, so a
CNF solved anywhere (another machine, a competition run) can be turned back into a strategy.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pomsat.compiler import __version__
from pomsat.compiler.encodings.base import EncodingInfo
from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.files import write_atomic
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import StrategyClass
from pomsat.compiler.varpool import Family

FORMAT = "pomsat-symbols/1"


def map_path_for(cnf_path: Path) -> Path:
    """``out.cnf[.gz|.xz]`` → ``out.map.json``."""
    name = Path(cnf_path).name
    for suffix in (".gz", ".xz"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
    if name.endswith(".cnf"):
        name = name[:-4]
    return Path(cnf_path).with_name(name + ".map.json")


@dataclass(frozen=True)
class SymbolMap:
    data: dict[str, Any]

    @property
    def cls(self) -> StrategyClass:
        return StrategyClass.from_dict(self.data["class"])

    @property
    def num_vars(self) -> int:
        return int(self.data["cnf"]["variables"])

    @property
    def update_keys(self) -> list[tuple[int, int]] | None:
        """The (observation, action) keys whose memory update the CNF defines; None if the map
        does not say (maps written before it did: every key is read)."""
        flat = self.data.get("update_keys")
        if flat is None:
            return None
        return [(int(flat[i]), int(flat[i + 1])) for i in range(0, len(flat), 2)]

    def family(self, name: str) -> Family | None:
        for f in self.data["families"]:
            if f["name"] == name:
                return Family.from_json(f)
        return None

    def check_model(self, pomdp: Pomdp) -> None:
        """The map must belong to this model: same fingerprint (names, transitions)."""
        if self.data["model"]["fingerprint"] != pomdp.fingerprint():
            raise ModelError(
                f"the symbol map was made for model {self.data['model']['name']!r} "
                f"(fingerprint {self.data['model']['fingerprint']}), not for this one ({pomdp.fingerprint()})"
            )


def build_map(pomdp: Pomdp, info: EncodingInfo, num_clauses: int, gbd_hash: str) -> SymbolMap:
    data = {
        "format": FORMAT,
        "pomsat": __version__,
        "model": {
            "name": pomdp.name,
            "fingerprint": pomdp.fingerprint(),
            "states": list(pomdp.state_names),
            "actions": list(pomdp.action_names),
            "observations": list(pomdp.obs_names),
        },
        "class": info.cls.as_dict(),
        "encoding": info.encoding,
        "k": info.k,
        "complete": info.complete,
        "cnf": {"variables": info.num_vars, "clauses": num_clauses, "gbd_hash": gbd_hash},
        "families": [f.as_json() for f in info.families],
        "extra": info.extra,
    }
    if info.update_keys is not None:
        # flat [z0, a0, z1, a1, ...]: the update keys the clauses define (every other key of the
        # M family is unconstrained, so its values in a solver's model mean nothing)
        data["update_keys"] = [x for key in info.update_keys for x in key]
    return SymbolMap(data)


def write_map(path: Path, symmap: SymbolMap) -> None:
    try:
        write_atomic(path, json.dumps(symmap.data, indent=1) + "\n", make_parents=False)
    except OSError as exc:
        raise UsageError(f"{path}: cannot write the symbol map: {exc.strerror or exc}") from None


def read_map(path: Path) -> SymbolMap:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ModelError(f"cannot read symbol map: {exc}", str(path)) from None
    if data.get("format") != FORMAT:
        raise ModelError(f"not a pomsat symbol map (format {data.get('format')!r}, expected {FORMAT})", str(path))
    return SymbolMap(data)
