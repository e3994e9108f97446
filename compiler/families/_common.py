"""What every family generator shares: finishing a builder with the family's own or the user's
targets, and the bookkeeping (labels, observation names) that ``--target`` specs select by.

Generators feed :class:`pomsat.compiler.model.PomdpBuilder` so that a generated model gets exactly the
checks a model read from a file gets (probabilities, observation consistency, absorbing targets).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence

from pomsat.compiler.model import Pomdp, PomdpBuilder, Prob
from pomsat.compiler.targets import apply_specs, replaces


@dataclass
class FamilyBuilder:
    """A :class:`PomdpBuilder` plus the labels and observation names of the generated states."""

    name: str
    builder: PomdpBuilder = field(init=False)
    labels: dict[str, set[str]] = field(default_factory=dict)
    obs_of: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.builder = PomdpBuilder(path=None, name=self.name)

    def declare(self, states: Sequence[str], actions: Sequence[str]) -> None:
        self.builder.declare_states(states)
        self.builder.declare_actions(actions)

    def observe(self, state: str, obs: str) -> None:
        self.builder.set_observation(state, obs)
        self.obs_of[state] = obs

    def label(self, label: str, states: Iterable[str]) -> None:
        self.labels.setdefault(label, set()).update(states)

    def move(self, state: str, action: str, dist: dict[str, Prob]) -> None:
        """δ(state, action) = dist (successor name -> probability)."""
        if self.builder.try_add_row(state, action, dist):
            return
        for succ, p in dist.items():
            self.builder.add_transition(state, action, succ, p)

    def absorbing(self, state: str, actions: Sequence[str]) -> None:
        """Self-loops on every action: the builder drops them while ``state`` is a target or avoid
        state, and they keep the model valid when ``--target``/``--avoid`` specs say otherwise."""
        for action in actions:
            self.move(state, action, {state: 1})

    def finish(
        self,
        initial: dict[str, Prob],
        targets: Iterable[str],
        avoid: Iterable[str],
        target_specs: Sequence[str] = (),
        avoid_specs: Sequence[str] = (),
    ) -> Pomdp:
        """Set the initial distribution and the family's targets/avoid (unless specs replace them)."""
        b = self.builder
        b.set_initial(initial)
        targets, avoid = list(targets), list(avoid)
        self.label("goal", targets)
        self.label("avoid", avoid)
        self.label("init", initial)
        if not replaces(target_specs):
            for s in targets:
                b.add_target(s)
        if not replaces(avoid_specs):
            for s in avoid:
                b.add_avoid(s)
        apply_specs(b, target_specs, avoid_specs, self.labels, self.obs_of, None)
        return b.build()
