"""Strategy classes (what is searched for) and strategies (what is found), docs/semantics.md.

A strategy is kept in support form (Prop. 1 of the paper): for each action key the set of actions
played with positive probability, for each update key the set of possible next memory states.
Both controllers share one representation: ``actions[(m, z)]``; the paper's controller simply has
the same set for every observation ``z`` (its action key is the memory state alone).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping

from pomsat.compiler.errors import ModelError, UsageError
from pomsat.compiler.model import Pomdp

Kind = Literal["memoryless", "fsc"]
Controller = Literal["obs", "paper"]
KINDS = ("memoryless", "fsc")
CONTROLLERS = ("obs", "paper")


def int_or_auto(value: str | int | None, what: str) -> int | str | None:
    """A whole number >= 0, ``"auto"`` or None, from an option's text; else a :class:`UsageError`.

    >>> int_or_auto("3", "memory"), int_or_auto("auto", "k"), int_or_auto(None, "k")
    (3, 'auto', None)
    >>> int_or_auto("two", "memory")
    Traceback (most recent call last):
    ...
    pomsat.compiler.errors.UsageError: memory must be a whole number or 'auto', got 'two'
    """
    if value is None or value == "auto":
        return value
    if isinstance(value, bool):
        raise UsageError(f"{what} must be a whole number or 'auto', got {value!r}")
    try:
        number = int(value)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be a whole number or 'auto', got {value!r}") from None
    if number < 0:
        raise UsageError(f"{what} must not be negative, got {number}")
    return number


@dataclass(frozen=True)
class StrategyClass:
    """What is searched for: memoryless, or a finite-state controller (``fsc``) with ``memory`` states.

    ``controller``: ``obs`` (actions depend on memory and observation) or ``paper`` (on memory
    only); ``deterministic``: one action per key and one successor per update key.

    >>> StrategyClass("fsc", 2).label(), StrategyClass(deterministic=True).label()
    ('fsc-obs-mu2', 'memoryless-det')
    >>> StrategyClass.from_dict(StrategyClass("fsc", 3, "paper").as_dict()) == StrategyClass("fsc", 3, "paper")
    True
    """

    kind: Kind = "memoryless"
    memory: int = 1
    controller: Controller = "obs"
    deterministic: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("memoryless", "fsc"):
            raise UsageError(f"unknown strategy kind {self.kind!r} (expected memoryless or fsc)")
        if self.controller not in ("obs", "paper"):
            raise UsageError(f"unknown controller {self.controller!r} (expected obs or paper)")
        if self.memory < 1:
            raise UsageError(f"memory must be at least 1, got {self.memory}")
        if self.kind == "memoryless" and (self.memory != 1 or self.controller != "obs"):
            raise UsageError("a memoryless strategy has memory 1 and the obs controller")

    @property
    def paper_controller(self) -> bool:
        return self.controller == "paper"

    def as_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "memory": self.memory,
            "controller": self.controller,
            "deterministic": self.deterministic,
        }

    @classmethod
    def from_options(cls, strategy: str | None = None, memory: str | int | None = None,
                     controller: str = "obs", deterministic: bool = False, *, max_memory: int = 4,
                     spell: Callable[[str], str] = str) -> "tuple[StrategyClass, ...]":
        """The classes loose options ask for, smallest memory first (the one parser of class options).

        ``strategy``: memoryless or fsc (default: fsc when ``memory`` is given, else memoryless);
        ``memory``: a number, ``"auto"`` (1..``max_memory``, searched in order) or None (1).
        ``spell`` turns an option's name (``memory``, ``max_memory``, ...) into the caller's spelling
        for error messages (the command line says ``--max-memory``, a suite file ``max_memory``).

        >>> StrategyClass.from_options(memory=2)
        (StrategyClass(kind='fsc', memory=2, controller='obs', deterministic=False),)
        >>> [c.label() for c in StrategyClass.from_options("fsc", "auto", "paper", max_memory=3)]
        ['fsc-paper-mu1', 'fsc-paper-mu2', 'fsc-paper-mu3']
        >>> StrategyClass.from_options(controller="paper")
        Traceback (most recent call last):
        ...
        pomsat.compiler.errors.UsageError: controller paper needs strategy fsc (its mu=1 is a blind strategy, not memoryless)
        """
        if strategy is not None and strategy not in KINDS:
            raise UsageError(f"unknown {spell('strategy')} {strategy!r} (expected memoryless or fsc)")
        if controller not in CONTROLLERS:
            raise UsageError(f"unknown {spell('controller')} {controller!r} (expected obs or paper)")
        count = int_or_auto(memory, spell("memory"))
        kind = strategy or ("fsc" if memory is not None else "memoryless")
        if kind == "memoryless":
            if count not in (None, 1):
                raise UsageError(f"{spell('strategy')} memoryless takes no {spell('memory')} other than 1")
            if controller == "paper":
                raise UsageError(f"{spell('controller')} paper needs {spell('strategy')} fsc "
                                 "(its mu=1 is a blind strategy, not memoryless)")
            return (cls("memoryless", 1, "obs", bool(deterministic)),)
        if count == "auto":
            if isinstance(max_memory, bool) or not isinstance(max_memory, int) or max_memory < 1:
                raise UsageError(f"{spell('max_memory')} must be at least 1")
            sizes = list(range(1, max_memory + 1))
        elif count is None:
            sizes = [1]
        elif int(count) < 1:
            raise UsageError(f"{spell('memory')} must be at least 1")
        else:
            sizes = [int(count)]
        return tuple(cls("fsc", m, controller, bool(deterministic)) for m in sizes)  # type: ignore[arg-type]

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "StrategyClass":
        return StrategyClass(
            kind=d.get("kind", "memoryless"),
            memory=int(d.get("memory", 1)),
            controller=d.get("controller", "obs"),
            deterministic=bool(d.get("deterministic", False)),
        )

    def label(self) -> str:
        if self.kind == "memoryless":
            base = "memoryless"
        else:
            base = f"fsc-{self.controller}-mu{self.memory}"
        return base + ("-det" if self.deterministic else "")


@dataclass
class Strategy:
    """A finite-state controller in support form, over a model's ids.

    ``actions[(m, z)]``: actions played in memory ``m`` at current observation ``z``.
    ``update[(m, z2, a)]``: next memory states after playing ``a`` in ``m`` and seeing ``z2``
    (the successor's observation). For memory 1 the update is always ``{0}`` and may be omitted.
    """

    cls: StrategyClass
    actions: dict[tuple[int, int], frozenset[int]]
    update: dict[tuple[int, int, int], frozenset[int]] = field(default_factory=dict)
    initial_memory: int = 0

    @property
    def memory(self) -> int:
        return self.cls.memory

    def act(self, m: int, z: int) -> frozenset[int]:
        return self.actions.get((m, z), frozenset())

    def next_memory(self, m: int, z2: int, a: int) -> frozenset[int]:
        if self.cls.memory == 1:
            return frozenset((0,))
        return self.update.get((m, z2, a), frozenset())

    # -- names --------------------------------------------------------------------------------
    @staticmethod
    def memory_name(m: int) -> str:
        return f"m{m}"

    def to_named(self, pomdp: Pomdp) -> dict[str, Any]:
        """The strategy with the model's own names, as written to YAML/JSON."""
        an, zn, mn = pomdp.action_names, pomdp.obs_names, self.memory_name
        out: dict[str, Any] = {"class": self.cls.as_dict(), "initial_memory": mn(self.initial_memory)}
        acts: dict[str, Any] = {}
        for m in range(self.memory):
            if self.cls.paper_controller:
                sets = {self.act(m, z) for z in range(pomdp.num_obs) if self.act(m, z)}
                union = frozenset().union(*sets) if sets else frozenset()
                acts[mn(m)] = sorted(an[a] for a in union)
            else:
                acts[mn(m)] = {
                    zn[z]: sorted(an[a] for a in self.act(m, z))
                    for z in range(pomdp.num_obs)
                    if self.act(m, z)
                }
        out["actions"] = acts
        if self.memory > 1:
            upd: dict[str, Any] = {}
            for (m, z2, a), ms in sorted(self.update.items()):
                upd.setdefault(mn(m), {}).setdefault(zn[z2], {})[an[a]] = sorted(mn(x) for x in ms)
            out["update"] = upd
        return out

    @staticmethod
    def from_named(data: Mapping[str, Any], pomdp: Pomdp, path: str | None = None) -> "Strategy":
        """Inverse of :meth:`to_named`; unknown names are a :class:`ModelError`."""

        def look(table: tuple[str, ...], name: str, what: str) -> int:
            try:
                return table.index(str(name))
            except ValueError:
                raise ModelError(f"unknown {what} {name!r} in strategy", path) from None

        try:
            cls = StrategyClass.from_dict(data["class"])
            mem_names = tuple(Strategy.memory_name(m) for m in range(cls.memory))
            actions: dict[tuple[int, int], frozenset[int]] = {}
            for mname, entry in data["actions"].items():
                m = look(mem_names, mname, "memory state")
                if cls.paper_controller:
                    aset = frozenset(look(pomdp.action_names, a, "action") for a in entry)
                    for z in range(pomdp.num_obs):
                        actions[(m, z)] = aset
                else:
                    for zname, alist in entry.items():
                        z = look(pomdp.obs_names, zname, "observation")
                        actions[(m, z)] = frozenset(look(pomdp.action_names, a, "action") for a in alist)
            update: dict[tuple[int, int, int], frozenset[int]] = {}
            for mname, by_obs in (data.get("update") or {}).items():
                m = look(mem_names, mname, "memory state")
                for zname, by_act in by_obs.items():
                    z = look(pomdp.obs_names, zname, "observation")
                    for aname, mlist in by_act.items():
                        a = look(pomdp.action_names, aname, "action")
                        update[(m, z, a)] = frozenset(look(mem_names, x, "memory state") for x in mlist)
            m0 = look(mem_names, data.get("initial_memory", "m0"), "memory state")
        except (KeyError, TypeError, AttributeError) as exc:
            raise ModelError(f"malformed strategy: {exc}", path) from None
        return Strategy(cls=cls, actions=actions, update=update, initial_memory=m0)
