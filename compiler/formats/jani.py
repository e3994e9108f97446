"""Reader of JANI models (``.jani``) through stormpy, the optional extra PRISM also needs.

Storm's users keep models in JANI as well as PRISM. Storm parses and builds the JANI model (its
labels, choice labels and state valuations), and its sparse model is read here, in process, as
the PRISM reader reads its own (states named by their valuations, actions by the choice labels,
``choice0`` ... without): ``--target label:NAME``, ``--objective 'GF "goal"'``. JANI files with undefined constants are refused
(give them in the file; ``--const`` is PRISM's). Without stormpy: one line saying so (exit 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from pomsat.compiler.errors import ModelError
from pomsat.compiler.model import Pomdp


def read(path: str, targets: Sequence[str] = (), avoid: Sequence[str] = ()) -> Pomdp:
    """Build ``path`` with Storm and read it as the DRN Storm writes of it.

    >>> import os, stormpy                        # doctest: +SKIP
    >>> read(os.path.join(os.path.dirname(stormpy.__file__), "examples/files/dtmc/die.jani"),
    ...      ["label:done"]).num_states          # doctest: +SKIP
    13
    """
    try:
        import stormpy  # noqa: PLC0415  (optional: stormpy, the prism extra)
    except ImportError:
        raise ModelError("reading JANI needs stormpy (pip install 'pomsat[prism]')", path) from None
    try:
        model, _properties = stormpy.parse_jani_model(str(path))
    except RuntimeError as exc:
        raise ModelError(f"Storm could not parse the JANI model: {str(exc).strip().splitlines()[-1]}", path) from None
    if model.has_undefined_constants:
        raise ModelError("the JANI model has undefined constants (define them in the file)", path)
    options = stormpy.BuilderOptions()
    options.set_build_all_labels()
    options.set_build_choice_labels()
    options.set_build_state_valuations()
    try:
        built = stormpy.build_model(model, options=options)
    except RuntimeError as exc:
        raise ModelError(f"Storm could not build the JANI model: {str(exc).strip().splitlines()[-1]}", path) from None
    return _convert(stormpy, built, path, targets, avoid)


def _convert(stormpy, model, path: str, targets: Sequence[str], avoid: Sequence[str]) -> Pomdp:  # noqa: ANN001
    """Storm's built sparse model as a POMDP (an MDP or DTMC is fully observable)."""
    from fractions import Fraction  # noqa: PLC0415  (standard library, needed only here)

    from pomsat.compiler.formats.prism import _observation_names, _probability, _valuation_name  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)
    from pomsat.compiler.model import PomdpBuilder  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)
    from pomsat.compiler.targets import apply_specs  # noqa: PLC0415  (loaded on first use: keeps the import light and the module graph acyclic)

    kind = str(model.model_type).rsplit(".", 1)[-1]
    if kind not in ("POMDP", "MDP", "DTMC"):
        raise ModelError(f"a {kind} model; pomsat reads pomdp, mdp and dtmc models", path)
    n = model.nr_states
    names = [str(s) for s in range(n)]
    if model.has_state_valuations():
        named = [_valuation_name(model.state_valuations, s) for s in range(n)]
        if len(set(named)) == n:
            names = named
    b = PomdpBuilder(path, name=Path(path).stem)
    b.declare_states(names)
    obs_of: dict[str, str] | None = None
    if kind == "POMDP":
        obs_names = _observation_names(model)
        obs_of = {names[s]: obs_names[model.get_observation(s)] for s in range(n)}
        for s in range(n):
            b.set_observation(names[s], obs_of[names[s]])
    matrix = model.transition_matrix
    labelling = model.choice_labeling if model.has_choice_labeling() else None
    for s in range(n):
        start, end = matrix.get_row_group_start(s), matrix.get_row_group_end(s)
        for c in range(start, end):
            choice_labels = sorted(labelling.get_labels_of_choice(c)) if labelling is not None else []
            action = "+".join(choice_labels) if choice_labels else f"choice{c - start}"
            for entry in matrix.get_row(c):
                b.add_transition(names[s], action, names[entry.column], _probability(entry.value))
    init = sorted(int(s) for s in model.initial_states)
    b.set_initial({names[s]: Fraction(1, len(init)) for s in init})
    labels = {lab: {names[s] for s in model.labeling.get_states(lab)} for lab in model.labeling.get_labels()}
    if not targets:
        raise ModelError("the target set is empty: give --target label:NAME or --objective "
                         f"(labels in this file: {', '.join(sorted(set(labels) - {'init', 'deadlock'})) or 'none'})", path)
    apply_specs(b, targets, avoid, labels, obs_of, path)
    return b.build()
