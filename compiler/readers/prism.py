"""Reader of PRISM models (``.prism``/``.nm``) through the optional ``stormpy`` extra.

PRISM is a language, not a format: only Storm can build the state space. So this reader asks
stormpy to build the model (with choice labels and all labels), makes a POMDP canonic (Storm's
observation-consistent action order, docs/solvers.md), exports it as DRN into a temporary file and
reads that with :mod:`compiler.readers.drn`. Targets come from PRISM labels:
``--target label:goal``. Without stormpy installed: a UsageError naming the extra.
"""

from __future__ import annotations

import os
import re
import tempfile
from typing import Any, Sequence

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.model import Pomdp
from pomsat.compiler.readers.drn import parse_drn

_WHERE = re.compile(r"at (\d+):(\d+)")  # Storm's parse errors say "Parsing error at LINE:COL"


def _stormpy() -> Any:
    try:
        import stormpy
        import stormpy.pomdp  # noqa: F401  (make_canonic lives here)
    except ImportError:
        raise UsageError("reading PRISM models needs stormpy: pip install 'pomsat[prism]'") from None
    return stormpy


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    """Build a PRISM POMDP/MDP with stormpy and read it as DRN."""
    stormpy = _stormpy()
    try:
        program = stormpy.parse_prism_program(path)
    except RuntimeError as exc:
        text = str(exc).strip()
        m = _WHERE.search(text)
        raise ModelError(f"PRISM: {text.splitlines()[0]}", path, int(m.group(1)) if m else None) from None
    undefined = [c.name for c in program.constants if not c.defined]
    if undefined:
        raise ModelError(f"PRISM: undefined constants {', '.join(undefined)} (define them in the file)", path)
    options = stormpy.BuilderOptions()
    options.set_build_choice_labels()
    options.set_build_all_labels()
    try:
        model = stormpy.build_model(program, options=options)
        if model.model_type == stormpy.models.ModelType.POMDP:
            model = stormpy.pomdp.make_canonic(model)
    except RuntimeError as exc:
        raise ModelError(f"Storm could not build the model: {str(exc).strip().splitlines()[0]}", path) from None
    with tempfile.TemporaryDirectory(prefix="pomsat-prism-") as tmp:
        drn_path = os.path.join(tmp, "model.drn")
        stormpy.io.export_to_drn(model, drn_path)
        with open(drn_path, encoding="utf-8") as fh:
            name = os.path.splitext(os.path.basename(path))[0]
            return parse_drn(fh, f"{path} (as DRN exported by Storm)", targets, avoid, name=name)
