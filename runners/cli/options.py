"""Command-line options shared by several commands, so that each means the same everywhere.

docs/interfaces.md: the class options and the model options are spelled and interpreted here once.
"""

from __future__ import annotations

import argparse
import math

from pomsat.compiler.encodings import ENCODINGS
from pomsat.compiler.errors import UsageError
from pomsat.compiler.load import load_model
from pomsat.compiler.model import Pomdp
from pomsat.compiler.strategy.classes import StrategyClass, int_or_auto

#: --max-memory of --memory auto when not given
DEFAULT_MAX_MEMORY = 4


# -- argparse types: a usage mistake is caught while parsing (exit 2, one line), never later ------
#: the largest --memory / --k taken (far beyond any instance a SAT solver could read; larger
#: numbers overflow the 64-bit variable ids)
LARGEST = 10**9


def positive_int(text: str) -> int:
    """A whole number >= 1 (``--max-memory``, ``--jobs``, ...).

    >>> positive_int("3")
    3
    >>> positive_int("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a whole number >= 1, got '0'
    """
    value = _whole(text)
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def nonnegative_int(text: str) -> int:
    """A whole number >= 0 (``--seed``)."""
    value = _whole(text)
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def positive_int_or_auto(text: str) -> int | str:
    """``auto`` or a whole number >= 1 (``--memory``, ``--k``).

    >>> positive_int_or_auto("auto"), positive_int_or_auto("2")
    ('auto', 2)
    """
    if text == "auto":
        return text
    value = _whole(text)
    if value is None or value < 1 or value > LARGEST:
        raise argparse.ArgumentTypeError(f"expected a whole number from 1 to {LARGEST} or 'auto', got {text!r}")
    return value


def positive_number(text: str) -> float:
    """A finite number > 0 (``--time-limit`` in seconds, ``--mem-limit`` in MB).

    >>> positive_number("2.5")
    2.5
    >>> positive_number("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected a finite number > 0, got 'nan'
    """
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0 or not _plain_number(text):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def printable_name(text: str) -> str:
    """A non-empty name without control characters (``--solver``, ``--target`` specs)."""
    if not text.strip() or not text.isprintable():
        raise argparse.ArgumentTypeError(f"expected a non-empty name of printable characters, got {text!r}")
    return text


def _plain_number(text: str) -> bool:
    # int()/float() also take '1_0', '٣' and surrounding blanks: an option is plain ASCII digits
    return text.isascii() and "_" not in text and text == text.strip()


def _whole(text: str) -> int | None:
    if not _plain_number(text):
        return None
    try:
        return int(text)
    except ValueError:
        return None


def add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", metavar="MODEL", help="model file (.yaml/.json/.drn/.pomdp/.prism) or family spec (escape:5)")
    p.add_argument("--target", action="append", default=None, metavar="SPEC", type=printable_name,
                   help="target states: label:NAME, !label:NAME, obs:NAME or states:a,b (repeatable; replaces the model's own)")
    p.add_argument("--avoid", action="append", default=None, metavar="SPEC", type=printable_name,
                   help="avoid (losing, absorbing) states, same forms as --target")
    p.add_argument("--const", default=None, metavar="N=6,R=2",
                   help="PRISM: values of the constants the file leaves undefined")
    p.add_argument("--prop", default=None, metavar="PROPERTY",
                   help="PRISM: target and avoid states from a property, as Storm takes it: "
                        "'Pmax=? [!\"bad\" U \"goal\"]', 'P>=1 [F goal]' or 'F \"goal\"'")
    p.add_argument("--objective", default=None, metavar="LTL",
                   help="the objective instead of --target: 'F a', 'a U b', 'G !a', 'GF a', 'FG a', "
                        "'GF a & GF b', each with '& G !b'; atoms are labels, observations, states "
                        "(Cassandra atom N: pN), PRISM's 'Pmax=? [GF \"goal\"]' too")


def encoding_of(args: argparse.Namespace, pomdp: Pomdp | None = None) -> str:
    """``--encoding``, or its default: layered for reachability, rank (complete for every
    class, and the only co-Büchi encoding) for an infinite-play objective."""
    if getattr(args, "encoding", None):
        return str(args.encoding)
    return "rank" if pomdp is not None and pomdp.acceptance is not None else "layered"


def model_from_args(args: argparse.Namespace) -> Pomdp:
    return load_model(args.model, targets=args.target or (), avoid=args.avoid or (),
                      constants=getattr(args, "const", None), prop=getattr(args, "prop", None),
                      objective=getattr(args, "objective", None))


def add_class_options(p: argparse.ArgumentParser, *, auto: str = "the smallest that wins",
                      strategy_auto: bool = False) -> None:
    """The strategy-class options; ``auto`` says what ``--memory auto`` does in this command;
    ``strategy_auto``: the command offers ``--strategy auto`` (``pomsat solve``)."""
    if strategy_auto:
        p.add_argument("--strategy", choices=("auto", "memoryless", "fsc"), default=None,
                       help="strategy class; auto (the default without class options): a winning strategy "
                            "fast, then the smallest the time budget allows, and no-strategy only when no "
                            "strategy of any kind exists; fsc is the default when --memory is given")
    else:
        p.add_argument("--strategy", choices=("memoryless", "fsc"), default=None,
                       help="strategy class (default: memoryless, or fsc when --memory is given)")
    p.add_argument("--memory", default=None, metavar="N|auto", type=positive_int_or_auto,
                   help=f"memory states of the controller ('auto': {auto}, 1 to --max-memory)")
    p.add_argument("--max-memory", type=positive_int, default=None, metavar="N",
                   help=f"upper bound for --memory auto (default {DEFAULT_MAX_MEMORY})"
                        + (" and for --strategy auto's memory sizes (default 32)" if strategy_auto else ""))
    p.add_argument("--controller", choices=("obs", "paper"), default="obs",
                   help="obs: actions depend on memory and observation (default); paper: on memory only (the paper's Section 4)")
    p.add_argument("--deterministic", action="store_true", help="one action per key and one memory successor per update key")
    p.add_argument("--k", default="auto", metavar="N|auto", type=positive_int_or_auto,
                   help="path-length bound of the layered/paper encodings ('auto': deepen until SAT or complete)")
    p.add_argument("--encoding", choices=tuple(ENCODINGS), default=None,
                   help="CNF encoding (default layered, rank for --objective GF/FG/G"
                        + ("; --strategy auto picks its own)" if strategy_auto else ")"))
    p.add_argument("--no-preprocess", dest="preprocess", action="store_false",
                   help="skip reachability / MDP-winning-region / distance preprocessing")
    p.add_argument("--no-symmetry", dest="symmetry", action="store_false",
                   help="no symmetry breaking between interchangeable memory states")


def flag(name: str) -> str:
    """An option's name as the command line spells it (``max_memory`` -> ``--max-memory``)."""
    return "--" + name.replace("_", "-")


def classes_from_args(args: argparse.Namespace) -> tuple[StrategyClass, ...]:
    """The classes the class options ask for, smallest memory first (one, or 1..max for auto)."""
    max_memory = DEFAULT_MAX_MEMORY if args.max_memory is None else args.max_memory
    return StrategyClass.from_options(args.strategy, args.memory, args.controller, args.deterministic,
                                      max_memory=max_memory, spell=flag)


def auto_strategy(args: argparse.Namespace) -> bool:
    """Whether ``pomsat solve`` runs the ``--strategy auto`` schedule: asked for, or none of the
    options of a fixed search given (--strategy, --memory, --controller paper, --deterministic,
    --k N, --encoding), which ``--strategy auto`` refuses."""
    given = [name for name, on in (("--memory", args.memory is not None),
                                   ("--controller paper", args.controller == "paper"),
                                   ("--deterministic", args.deterministic),
                                   ("--k", args.k != "auto"),
                                   ("--encoding", getattr(args, "encoding", None) is not None)) if on]
    if args.strategy == "auto":
        if given:
            raise UsageError(f"--strategy auto takes no {', '.join(given)} (it picks memory sizes and "
                             "encodings itself); use --strategy memoryless or fsc for a fixed search")
        return True
    return args.strategy is None and not given


def k_from_args(args: argparse.Namespace) -> int | str:
    k = int_or_auto(args.k, "--k")
    return "auto" if k is None else k
