"""``pomsat solve --strategy auto`` (the default without class options): a verified winning
strategy as fast as the fastest route gives one, then a bounded narrowing of its size (at least
:data:`NARROW_FLOOR_S`, a share of the budget); "no-strategy" only when no strategy of any kind exists.

The schedule (docs/semantics.md, "The default answer path"), under one wall-clock budget
(``--time-limit``, default :data:`AUTO_BUDGET_S`, counted from the command's start):

1. the belief-support algorithm (:mod:`pomsat.compiler.explicit`) starts at once, in a forked
   child: "losing" is the answer ``no-strategy`` (no strategy of any kind, complete); "winning"
   gives a verified witness controller — usually within milliseconds — and an upper bound on the
   memory worth searching; the witness read as memoryless
   (:func:`~pomsat.compiler.strategy.shrink.memoryless_projections`) replaces it where the
   verifier accepts that. The memoryless abstraction refinement (:mod:`pomsat.compiler.quotient`)
   can run beside it in a second child for :data:`QUOTIENT_SHARE` of the budget (0: off, as the
   traps engine refuted memoryless faster on every gridworld measured);
2. the SAT route runs from the start (after :data:`SAT_DELAY_S`), one memory size at a time while
   a forked child still computes, two at once afterwards (one per core): memoryless, then doubling
   μ = 2, 4, 8, … below the witness, then the sizes in between; each size runs two lanes at once,
   the traps engine (:mod:`pomsat.runners.solve.traps`, complete) in a worker forked from a
   :class:`~pomsat.runners.process.forked.Zygote` (its own core, the model already loaded) and,
   in the size's thread, the layered encoding with deepening k (SAT often comes at a small k)
   for half the slice, then the complete ``rank`` encoding (its UNSAT is a proof, and proves
   every smaller size insufficient too); the first decisive answer stops the other lane. The
   only size left between the proof and the smallest winner gets the rest of the phase for its
   traps search (:meth:`_Schedule._extend_sole`). Where ``fork`` is missing traps runs first in
   the thread (:data:`_TRAPS_PART` of the slice), then the encodings; without python-sat, the
   encodings only. Once the time limit stops a size's compile, no larger size is started (its
   slice, a share of what is left, could only be smaller); a size that ran out of its slice runs
   again when :data:`_RETRY_FACTOR` times that slice is left;
3. the first verified answer fixes ``first_answer_s``; from then on the narrowing (smaller sizes,
   between the largest μ proven insufficient and the smallest found) may take the largest of
   :data:`NARROW_FACTOR` times ``first_answer_s``, :data:`NARROW_FLOOR_S` and
   :data:`NARROW_SHARE` of the budget more (:func:`narrow_window`), unless asked for more
   (``minimize``: ``True`` for the whole budget, a number of seconds for that much);
4. when that window, the budget, or the question is over (proven minimal, or nothing left to try),
   every attempt still running is cancelled: a compile stops at its next clause block, a solver's
   whole process tree is killed (the race's cancel token), a traps worker is stopped (SIGTERM, then SIGKILL after a second),
   the belief-support child is killed; each is recorded (``"cancelled": true`` in ``attempts``, listed in
   ``schedule.cancelled``).

A found strategy is reduced to the memory states its play reaches, memory states that behave
alike are merged, and it is verified again, so the memory reported is what the strategy uses.
``memory_minimal`` says whether every smaller size was proven insufficient; ``schedule`` says how
the budget went (``first_answer_s``, ``first_answer_by``, ``narrow_budget_s``, ``stopped``,
``cancelled``). Every attempt is listed in ``attempts`` (the explicit one with encoding
``explicit``). The search calls :func:`pomsat.runners.solve.search.solve` once per memory size and
encoding; nothing is printed here.
"""

from __future__ import annotations

import dataclasses
import math
import queue
import threading
import time
from typing import TYPE_CHECKING, Any, Callable

from pomsat.compiler import __version__
from pomsat.compiler.explicit import ExplicitResult, ExplicitStopped, explicit
from pomsat.compiler.model import Pomdp
from pomsat.compiler.quotient import QuotientResult, QuotientStopped, memoryless_quotient
from pomsat.compiler.result import (ANSWER_UNKNOWN, ERROR, EXPLICIT, NO_STRATEGY, PREPROCESS, TIMEOUT, TRIVIAL, WINNING,
                                    explicit_answer)
from pomsat.compiler.strategy.shrink import (drop_unused_memory, memoryless_projections, merge_equivalent_memory,
                                             merge_memory_greedy)
from pomsat.compiler.strategy.classes import Strategy, StrategyClass
from pomsat.compiler.strategy.verify import verify
from pomsat.runners.process import forked
from pomsat.runners.process.executor import Cancel
from pomsat.runners.solvers.registry import Registry, load_registry
from pomsat.runners.solve.search import SolveRequest, SolveResult, solve

if TYPE_CHECKING:
    from pomsat.runners.solve.traps import TrapsOutcome

#: the budget of the whole command when no --time-limit is given, seconds
AUTO_BUDGET_S = 120.0
#: the largest memory size the doubling tries (unless --max-memory says otherwise)
AUTO_MAX_MEMORY = 32
#: after the first verified answer, narrowing takes at most this many times what that answer took,
NARROW_FACTOR = 2.0
#: ... but never less than this many seconds ...
NARROW_FLOOR_S = 2.0
#: ... nor less than this share of the budget (the witness comes in milliseconds: twice that
#: closed the window before a SAT size had compiled)
NARROW_SHARE = 0.1
#: the SAT route starts this long after the command (0: at once, beside the belief-support child)
SAT_DELAY_S = 0.0
#: the memoryless abstraction refinement may take this share of the budget
QUOTIENT_SHARE = 0.0
#: the explicit result's witness_note when its witness was replaced by a memoryless projection
PROJECTED = "memoryless projection of the witness"
#: ... and its prefix when memory states of the witness were folded together (each fold verified)
MERGED = "memory states folded"
#: CPU seconds the witness's folding may take: this many times the belief-support algorithm's, at
#: least MERGE_MIN_S and at most MERGE_MAX_S (it delays the first answer by that much at most)
MERGE_FACTOR, MERGE_MIN_S, MERGE_MAX_S = 2.0, 0.3, 2.0
#: SAT sizes tried at once (one per core)
_JOBS = 2
#: shares of what is left of the current phase given to one size: memoryless, doubling, narrowing
_SLICE = {"memoryless": 0.25, "double": 0.35, "narrow": 0.5}
#: share of a size's slice the traps engine gets first where it cannot run beside the encodings
#: (no fork): it refutes small memory where the encodings stall
_TRAPS_PART = 0.8
#: a size whose attempt ran out of its slice runs again when this many times that slice is left
_RETRY_FACTOR = 2.0
#: no attempt is started with less than this many seconds left
_MIN_SLICE_S = 0.5
#: how long the answer waits for cancelled attempts to finish stopping, seconds (a compile stops a
#: block later, a traps worker at its next poll; they are listed in ``still_stopping``, and nothing
#: they do changes the answer: it need not wait)
_JOIN_GRACE_S = 0.05


def auto_class(memory: int) -> StrategyClass:
    """The class searched at ``memory`` states: memoryless at 1, else the obs controller.

    >>> auto_class(1).label(), auto_class(4).label()
    ('memoryless', 'fsc-obs-mu4')
    """
    return StrategyClass("memoryless") if memory == 1 else StrategyClass("fsc", memory, "obs", False)


def doubling(lo: int, cap: int) -> list[int]:
    """The sizes of the doubling stage: powers of two from 2 up to ``cap``, none below ``lo``.

    >>> doubling(2, 32), doubling(3, 10), doubling(2, 1)
    ([2, 4, 8, 16, 32], [4, 8], [])
    """
    out, mu = [], 2
    while mu <= cap:
        if mu >= lo:
            out.append(mu)
        mu *= 2
    return out


def narrowing(lo: int, hi: int, failed: set[int]) -> list[int]:
    """Up to two sizes to try next in [lo, hi - 1], skipping those that already ran out of time:
    the one just below the smallest winner and the middle of the interval.

    >>> narrowing(3, 8, set()), narrowing(3, 8, {7}), narrowing(3, 4, set()), narrowing(5, 5, set())
    ([7, 5], [6, 4], [3], [])
    """
    open_ = [mu for mu in range(lo, hi) if mu not in failed]
    if not open_:
        return []
    picks = [open_[-1]]
    mid = open_[(len(open_) - 1) // 2]
    if mid != picks[0]:
        picks.append(mid)
    return picks


def narrow_window(first_answer_s: float, minimize: bool | float = False, budget: float = AUTO_BUDGET_S) -> float:
    """Seconds the narrowing may take after the first verified answer came at ``first_answer_s``.

    By default the largest of :data:`NARROW_FACTOR` times what the answer cost,
    :data:`NARROW_FLOOR_S` and :data:`NARROW_SHARE` of ``budget``; ``minimize=True``: no bound but
    the budget; a number: that many seconds.

    >>> narrow_window(0.5), narrow_window(0.5, budget=10), narrow_window(30, budget=10)
    (12.0, 2.0, 60.0)
    >>> narrow_window(0.5, True), narrow_window(0.5, 30)
    (inf, 30.0)
    """
    if minimize is True:
        return math.inf
    if minimize is False:
        return max(NARROW_FACTOR * max(0.0, first_answer_s), NARROW_FLOOR_S, NARROW_SHARE * max(0.0, budget))
    return float(minimize)


@dataclasses.dataclass
class _State:
    """What the schedule knows so far."""

    lo: int = 1  # every size below lo is proven to have no strategy
    best: Strategy | None = None  # smallest verified winning strategy found by SAT
    best_result: SolveResult | None = None
    failed: set[int] = dataclasses.field(default_factory=set)  # sizes whose attempt gave no answer
    attempts: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    times: dict[str, float] = dataclasses.field(
        default_factory=lambda: {"compile_s": 0.0, "solve_s": 0.0, "verify_s": 0.0, "explicit_s": 0.0})
    explicit: ExplicitResult | None = None
    explicit_timed_out: bool = False
    #: sizes the narrowing (after the first answer) started, in order
    narrowed: list[int] = dataclasses.field(default_factory=list)
    #: every size a SAT attempt was started for
    launched: set[int] = dataclasses.field(default_factory=set)
    #: seconds given to each size's last attempt
    given: dict[int, float] = dataclasses.field(default_factory=dict)
    #: the smallest size whose compile the time limit stopped: larger ones, with no more time (slices
    #: are shares of what is left), would only be stopped too
    compile_wall: int | None = None

    @property
    def hi(self) -> int | None:
        """The smallest verified memory so far (SAT's or the explicit witness's)."""
        mems = [s.memory for s in (self.best, self.explicit.strategy if self.explicit else None) if s is not None]
        return min(mems) if mems else None


@dataclasses.dataclass
class _Run:
    """One SAT size running in its own thread, with the token that cancels it and the instant its
    traps search ends (moved later when the size becomes the only one left: :meth:`_Schedule._extend_sole`)."""

    mu: int
    token: Cancel
    thread: threading.Thread
    traps_end: float = math.inf
    #: the traps search has all the phase: no layered or rank attempt after it
    traps_only: bool = False


def ranges_text(sizes: list[int]) -> str:
    """Sorted memory sizes as runs, so that a reason stays one short line.

    >>> ranges_text([1, 2, 4, 8]), ranges_text([3, 5, 6, 7, 9, 10, 11, 13, 14])
    ('1, 2, 4, 8', '3, 5-7, 9-11, 13, 14')
    """
    runs: list[list[int]] = []
    for mu in sizes:
        if runs and mu == runs[-1][-1] + 1:
            runs[-1].append(mu)
        else:
            runs.append([mu])
    return ", ".join(", ".join(map(str, r)) if len(r) < 3 else f"{r[0]}-{r[-1]}" for r in runs)


class _Schedule:
    """The schedule of the module's text: threads post what they found, the caller's thread decides."""

    def __init__(self, pomdp: Pomdp, req: SolveRequest, registry: Registry, say: Callable[[str], None],
                 max_memory: int, started: float, budget: float, minimize: bool | float) -> None:
        self.pomdp, self.req, self.registry, self.say = pomdp, req, registry, say
        self.max_memory, self.minimize = max_memory, minimize
        self.started, self.deadline, self.budget = started, started + budget, budget
        self.sat_from = time.monotonic() + SAT_DELAY_S
        self.st = _State()
        self.events: queue.Queue[tuple[Any, ...]] = queue.Queue()
        self.halt = threading.Event()  # stops the belief-support algorithm
        self.running: dict[int, _Run] = {}
        self.explicit_done = False
        self.quotient_done = False
        self.direct: SolveResult | None = None  # decided without a solver (PREPROCESS, TRIVIAL)
        self.first_at: float | None = None
        self.first_by: str | None = None
        self.cancelled: list[dict[str, Any]] = []
        self.error: BaseException | None = None
        self.zygote: forked.Zygote | None = None

    # -- the caller's thread ------------------------------------------------------------------
    def run(self) -> SolveResult:
        self.say(f"auto: belief-support algorithm, up to {max(0.0, self.deadline - time.monotonic()):.1f} s")
        child = forked.start(_explicit_until, (self.pomdp, self.deadline))  # before any thread starts
        self.zygote = _zygote(self.pomdp)  # forks the traps workers (also before any thread starts)
        q_deadline = min(self.deadline, self.started + QUOTIENT_SHARE * self.budget)
        q_child = forked.start(_quotient_until, (self.pomdp, q_deadline)) if QUOTIENT_SHARE > 0 else None
        self.quotient_done = QUOTIENT_SHARE <= 0
        if child is not None:
            explicit_thread = threading.Thread(target=self._explicit_watch, args=(child, time.perf_counter()),
                                               name="auto-explicit", daemon=True)
        else:
            explicit_thread = threading.Thread(target=self._explicit, name="auto-explicit", daemon=True)
        quotient_thread = threading.Thread(target=self._quotient, args=(q_child, q_deadline, time.perf_counter()),
                                           name="auto-quotient", daemon=True)
        explicit_thread.start()
        if not self.quotient_done:
            quotient_thread.start()
        stopped = "time limit"
        try:
            while True:
                why = self._settled()
                if why is not None:
                    stopped = why
                    break
                now = time.monotonic()
                until = self._phase_end()
                if now >= until:
                    stopped = "time limit" if until >= self.deadline else "narrowing budget"
                    break
                if now >= self.sat_from:
                    self._launch(until)
                    if not self.running and self.explicit_done and self.quotient_done:
                        # sizes left that only lack time (a smaller one's compile was stopped) are the budget's
                        stopped = ("nothing left to try" if self._next_size(ignore_wall=True) is None
                                   else "time limit" if until >= self.deadline else "narrowing budget")
                        break
                wait = until - now if now >= self.sat_from else min(until, self.sat_from) - now
                try:
                    event = self.events.get(timeout=max(0.0, wait))
                except queue.Empty:
                    continue
                self._take(event)
                self._cancel_useless()
                self._extend_sole()
        finally:
            self.halt.set()
            for forked_child in (child, q_child):
                if forked_child is not None:
                    forked_child.kill()
            for run in list(self.running.values()):
                self._cancel(run, stopped)
            explicit_thread.join()
            if quotient_thread.is_alive() or q_child is not None:
                quotient_thread.join()
            grace_end = time.monotonic() + _JOIN_GRACE_S
            for run in list(self.running.values()):  # a compile stops at its next block of clauses
                run.thread.join(max(0.0, grace_end - time.monotonic()))
            while not self.events.empty():  # what the cancelled attempts recorded
                self._take(self.events.get())
            if self.zygote is not None:  # its workers die with it
                self.zygote.close()
        if self.error is not None:
            raise self.error
        if self.direct is not None:
            return self.direct
        out = _finish(self.pomdp, self.st, self.registry.get(self.req.solver).name, self.req.certify)
        window = (narrow_window(self.first_at - self.started, self.minimize, self.budget)
                  if self.first_at is not None else None)
        out.first_answer_s = self.first_at - self.started if self.first_at is not None else None
        out.schedule = {
            "first_answer_s": round(out.first_answer_s, 4) if out.first_answer_s is not None else None,
            "first_answer_by": self.first_by,
            "narrow_budget_s": None if window is None or math.isinf(window) else round(window, 4),
            "minimize": self.minimize is not False,
            "stopped": stopped,
            "cancelled": self.cancelled,
            # cancelled attempts still stopping when the answer was given (their solvers are killed;
            # a compile stops at its next block of clauses, and nothing it does changes the answer)
            "still_stopping": sorted(self.running),
            "wall_s": round(time.monotonic() - self.started, 4),
        }
        if out.answer == WINNING and not out.memory_minimal and out.strategy is not None:
            out.reason += "; " + self._open_sizes(out.strategy.memory, stopped, window)
        return out

    def _open_sizes(self, memory: int, stopped: str, window: float | None) -> str:
        """What really left the sizes below ``memory`` open: which were tried, which never ran."""
        st = self.st
        open_ = list(range(st.lo, memory))
        tried = sorted(st.launched & set(open_))
        untried = [mu for mu in open_ if mu not in tried]
        span = f"memory {open_[0]}" if len(open_) == 1 else f"memory {open_[0]}-{open_[-1]}"
        why = {"narrowing budget": f"the narrowing window ({window:.1f} s after the first answer) closed"
                                   if window is not None else "the narrowing window closed",
               "time limit": "the time limit ran out",
               "nothing left to try": "every size left had run out of its time slice"}.get(stopped, stopped)
        parts = [f"{span} not proven insufficient: {why}"]
        if tried:
            parts.append("tried without a proof: " + ranges_text(tried))
        if untried:
            parts.append("never started: " + ranges_text(untried))
        hint = " (--minimize narrows with the whole time limit)" if self.minimize is False else ""
        return "; ".join(parts) + hint

    def _phase_end(self) -> float:
        if self.first_at is None:
            return self.deadline
        return min(self.deadline, self.first_at + narrow_window(self.first_at - self.started, self.minimize, self.budget))

    def _settled(self) -> str | None:
        """Why the question is over, or None."""
        st = self.st
        if self.error is not None:
            return "error"
        if self.direct is not None or (st.explicit is not None and not st.explicit.winning):
            return "decided"
        if st.hi is not None and st.lo >= st.hi:
            return "minimal"
        return None

    def _answered(self, by: str) -> None:
        if self.first_at is None:
            self.first_at, self.first_by = time.monotonic(), by
            self.sat_from = min(self.sat_from, self.first_at)  # narrowing need not wait

    def _next_size(self, ignore_wall: bool = False, left: float | None = None) -> int | None:
        """The next size to start; with ``left`` (seconds of the phase), also a size that ran out
        of its slice before, when at least :data:`_RETRY_FACTOR` times that slice is now there, or
        when it is the only size left and more than that slice is there."""
        mu = self._fresh_size(ignore_wall)
        if mu is not None or left is None:
            return mu
        st = self.st
        hi = st.hi
        cap = self.max_memory if hi is None else min(self.max_memory, hi - 1)
        share = _SLICE["narrow" if self.first_at is not None else "double"]
        for mu in sorted(st.failed):
            if not st.lo <= mu <= cap or mu in self.running:
                continue
            given = st.given.get(mu, 0.0)
            # the only size left runs again with all that is left, when that is more than it had
            # (it had a share, beside other sizes; obstacle:8 --minimize: memory 4 ran out at 45 s
            # of 120 and the schedule stopped with "nothing left to try")
            if share * left >= _RETRY_FACTOR * given or (self._sole_open(mu) and left > given):
                st.failed.discard(mu)
                return mu
        return None

    def _fresh_size(self, ignore_wall: bool = False) -> int | None:
        st = self.st
        hi = st.hi
        cap = self.max_memory if hi is None else min(self.max_memory, hi - 1)
        busy = st.failed | set(self.running)
        if st.best is not None:  # narrowing below the smallest SAT winner: a pair, then any open size
            picks = narrowing(st.lo, min(st.best.memory, cap + 1), st.failed)
            rest = [mu for mu in range(min(st.best.memory, cap + 1) - 1, st.lo - 1, -1)]
            return next((mu for mu in [*picks, *rest] if mu not in busy), None)
        if st.compile_wall is not None and not ignore_wall:
            cap = min(cap, st.compile_wall - 1)
        for mu in [1, *doubling(2, cap), *range(2, cap + 1)]:
            if st.lo <= mu <= cap and mu not in busy:
                return mu
        return None

    def _jobs(self) -> int:
        """SAT sizes at once: one per core the forked children leave free (at least one)."""
        return max(1, _JOBS - (not self.explicit_done) - (not self.quotient_done))

    def _launch(self, until: float) -> None:
        while len(self.running) < self._jobs():
            left = until - time.monotonic()
            if left < _MIN_SLICE_S:
                return
            mu = self._next_size(left=left)
            if mu is None:
                return
            share = _SLICE["memoryless"] if mu == 1 else _SLICE["double" if self.first_at is None else "narrow"]
            if mu in self.st.given:  # a retry: this size is the one left to try
                share = _SLICE["narrow"]
            sole = self._sole_open(mu)
            if sole:  # the last size between the proof and the winner: all the phase, all traps
                share = 1.0
            end = time.monotonic() + max(_MIN_SLICE_S, min(left, share * left))
            self.st.given[mu] = end - time.monotonic()
            token = Cancel()
            now = time.monotonic()
            part = 1.0 if sole or self.zygote is not None else _TRAPS_PART  # beside the encodings: all of it
            run = _Run(mu, token, threading.Thread(), traps_end=now + (end - now) * part, traps_only=sole)
            run.thread = threading.Thread(target=self._sat, args=(run, end), name=f"auto-mu{mu}", daemon=True)
            self.running[mu] = run
            self.st.launched.add(mu)
            if self.first_at is not None:
                self.st.narrowed.append(mu)
            run.thread.start()

    def _sole_open(self, mu: int) -> bool:
        """Whether ``mu`` is the only size left between the largest proven insufficient and the
        smallest winner (nothing else running): deciding it decides the question."""
        hi = self.st.hi
        return (hi is not None and self.st.lo <= mu < hi and not (set(self.running) - {mu})
                and all(m == mu for m in range(self.st.lo, hi)))

    def _extend_sole(self) -> None:
        """A running size that has become the only one left gets the rest of the phase for its
        traps search (restarting it would throw its learned clauses away)."""
        for mu, run in self.running.items():
            if not run.traps_only and self._sole_open(mu):
                run.traps_only = True
                run.traps_end = self._phase_end()

    def _cancel(self, run: _Run, why: str) -> None:
        if not run.token.cancelled:
            run.token.cancel()
            self.cancelled.append({"memory": run.mu, "why": why})

    def _cancel_useless(self) -> None:
        """Cancel sizes that can no longer matter: below a proof, or not below a winner."""
        hi = self.st.hi
        for mu, run in list(self.running.items()):
            if mu < self.st.lo:
                self._cancel(run, "proven insufficient")
            elif hi is not None and mu >= hi:
                self._cancel(run, "a smaller strategy won")

    def _take(self, event: tuple[Any, ...]) -> None:
        kind = event[0]
        if kind == "error":
            self.error = self.error or event[1]
            if event[2] is not None:
                self.running.pop(event[2], None)
            else:
                self.explicit_done = True
            return
        if kind == "quotient":
            _, result, record = event
            self.quotient_done = True
            self.st.attempts.append(record)
            self.st.times["verify_s"] += record.pop("verify_s", 0.0)
            if result is None:
                return
            if result.winning and result.strategy is not None:
                if self.st.best is None or self.st.best.memory > 1:
                    self.st.best = result.strategy
                    self.st.best_result = SolveResult(
                        pomdp=self.pomdp, strategy_class=result.strategy.cls, encoding="quotient",
                        solver={"name": "quotient", "version": __version__}, answer=WINNING, complete=True,
                        verified=True, strategy=result.strategy, status=EXPLICIT,
                        reason=f"a memoryless strategy (abstraction refinement, {result.families} quotient MDPs)")
                    self._answered("quotient")
            elif not result.winning:
                self.st.lo = max(self.st.lo, 2)
            return
        if kind == "explicit":
            _, result, record = event
            self.explicit_done = True
            self.st.attempts.append(record)
            self.st.times["explicit_s"] += record.get("solve_s") or 0.0
            self.st.times["verify_s"] += record.pop("verify_s", 0.0)
            if result is None:
                return
            self.st.explicit = result
            if not result.winning or result.strategy is not None:
                self._answered("explicit")
            elif not self.running:
                self.sat_from = time.monotonic()  # general strategies win, but no witness: SAT now
            return
        _, mu, results = event
        self.running.pop(mu, None)
        if results and results[0].status in (PREPROCESS, TRIVIAL):  # decided without a solver
            self.direct = results[0]
            return
        had = self.st.best
        self._take_sat(mu, results)
        if self.st.best is not None and self.st.best is not had:
            self._answered("sat")

    def _take_sat(self, mu: int, results: list[SolveResult]) -> None:
        st = self.st
        for r in results:
            for key in ("compile_s", "solve_s", "verify_s"):
                st.times[key] += r.times.get(key, 0.0)
            st.attempts.extend(r.attempts)
            if any(a.get("stopped") == "compile" and a.get("cancelled") is False for a in r.attempts):
                st.compile_wall = mu if st.compile_wall is None else min(st.compile_wall, mu)
            if r.answer == WINNING and r.strategy is not None:
                strategy = merge_equivalent_memory(drop_unused_memory(self.pomdp, r.strategy))
                if strategy is not r.strategy and not verify(self.pomdp, strategy).ok:
                    strategy = r.strategy  # cannot happen (same play); keep the verified one
                if strategy.memory > max(st.lo, 1):  # fold memory states (each fold verified), briefly
                    strategy = merge_memory_greedy(self.pomdp, strategy, MERGE_MIN_S)
                if st.best is None or strategy.memory < st.best.memory:
                    st.best, st.best_result = strategy, r
            elif r.answer == NO_STRATEGY and r.complete:
                st.lo = max(st.lo, mu + 1)
        if not any(r.answer != ANSWER_UNKNOWN for r in results):
            st.failed.add(mu)

    # -- worker threads -----------------------------------------------------------------------
    def _sat(self, run: _Run, end: float) -> None:
        """Size ``run.mu`` until ``end``. With a zygote, two lanes at once: the traps engine
        (complete, no k) in a worker until ``run.traps_end`` (which the schedule may move), and in
        this thread the layered encoding with deepening k (SAT often comes at a small k, where
        traps can take long) for half the slice, then the complete rank encoding; the first
        decisive answer stops the other lane. Without one, the same in turn: traps until
        ``run.traps_end``, then (unless ``run.traps_only``) layered and rank."""
        mu, token = run.mu, run.token
        out: list[SolveResult] = []
        try:
            if not _traps_available():  # no python-sat: the encodings and the solver binaries only
                run.traps_only = False
                out += self._encodings(run, end, token)
            elif self.zygote is not None:
                traps_token, lane = Cancel(token), Cancel(token)
                box: list[SolveResult] = []
                failed: list[BaseException] = []

                def traps_lane() -> None:
                    try:
                        box.append(_traps(self.pomdp, auto_class(mu), lambda: min(run.traps_end, self.deadline),
                                          traps_token, self.zygote))
                    except BaseException as exc:  # noqa: BLE001 - raised again in the size's thread
                        failed.append(exc)
                    if failed or _decisive(box[0]):
                        lane.cancel()

                self.say(f"auto: memory {mu}, traps engine beside the encodings, "
                         f"{max(0.0, run.traps_end - time.monotonic()):.1f} s")
                helper = threading.Thread(target=traps_lane, name=f"auto-mu{mu}-traps", daemon=True)
                helper.start()
                found = self._encodings(run, end, lane)
                if any(_decisive(r) for r in found):
                    traps_token.cancel()
                helper.join()  # else the traps search goes on alone until its end
                if failed:
                    raise failed[0]
                out += box + found
            else:
                self.say(f"auto: memory {mu}, traps engine, {max(0.0, run.traps_end - time.monotonic()):.1f} s")
                r = _traps(self.pomdp, auto_class(mu), lambda: min(run.traps_end, self.deadline), token)
                out.append(r)
                if not (_decisive(r) or token.cancelled or run.traps_only):
                    out += self._encodings(run, end, token)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            self.events.put(("error", exc, mu))
            return
        self.events.put(("sat", mu, out))

    def _encodings(self, run: _Run, end: float, token: Cancel) -> list[SolveResult]:
        """The layered encoding with deepening k for half of what is left until ``end``, then the
        complete rank encoding, each stopped by ``token``."""
        out: list[SolveResult] = []
        for encoding, part in (("layered", 0.5), ("rank", 1.0)):
            if token.cancelled or end - time.monotonic() < _MIN_SLICE_S or any(_decisive(r) for r in out):
                break
            slice_s = max(_MIN_SLICE_S, part * (end - time.monotonic()))
            workdir = self.req.workdir / f"mu{run.mu}-{encoding}" if self.req.workdir else None
            sub = dataclasses.replace(self.req, classes=(auto_class(run.mu),), encoding=encoding, k="auto",
                                      time_limit=min(slice_s, self.deadline - time.monotonic()),
                                      workdir=workdir, jobs=1, prepass=False)  # memoryless runs beside
            self.say(f"auto: memory {run.mu}, {encoding} encoding, {slice_s:.1f} s")
            out.append(solve(self.pomdp, sub, self.registry, cancel=token))
        return out

    def _explicit(self) -> None:
        """The belief-support algorithm in this thread (where pomsat cannot fork), until the
        budget ends or the schedule is over."""
        t0 = time.perf_counter()
        try:
            result = _explicit_until(self.pomdp, self.deadline, self.halt.is_set)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            self.events.put(("error", exc, None))
            return
        self._explicit_done(result, None, time.perf_counter() - t0)

    def _quotient(self, child: forked.Forked | None, deadline: float, t0: float) -> None:
        """The memoryless abstraction refinement: wait for its forked child, or run it here."""
        try:
            if child is not None:
                reply = child.wait()
                error = str(reply[1]) if reply is not None and reply[0] == forked.ERROR else None
                outcome = reply[1] if reply is not None and error is None else None
            else:
                error, outcome = None, _quotient_until(self.pomdp, deadline, self.halt.is_set)
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            self.events.put(("error", exc, None))
            return
        elapsed = time.perf_counter() - t0
        record: dict[str, Any] = {"memory": 1, "k": None, "encoding": "quotient", "complete": True,
                                  "solve_s": round(elapsed, 4)}
        result = outcome[0] if outcome is not None else None
        if error is not None:
            record.update(status=ERROR, complete=False, reason=error)
        elif result is None:
            record.update(status=TIMEOUT if not self.halt.is_set() else None, complete=False,
                          cancelled=self.halt.is_set())
        else:
            _, ok, verify_s = outcome  # type: ignore[misc]
            record.update(status=EXPLICIT, answer=WINNING if result.winning else NO_STRATEGY,
                          families=result.families, refuted=result.refuted, verify_s=verify_s)
            if result.winning:
                record["verified"] = ok
                if not ok:  # an internal error: never report an unverified strategy
                    record.update(complete=False, reason="internal error: the strategy failed verification")
                    result = None
        self.events.put(("quotient", result, record))

    def _explicit_watch(self, child: forked.Forked, t0: float) -> None:
        """Wait for the forked belief-support algorithm (killed when the schedule is over)."""
        try:
            reply = child.wait()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            self.events.put(("error", exc, None))
            return
        if reply is not None and reply[0] == forked.ERROR:
            self._explicit_done(None, str(reply[1]), time.perf_counter() - t0)
        else:
            self._explicit_done(reply[1] if reply is not None else None, None, time.perf_counter() - t0)

    def _explicit_done(self, outcome: tuple[ExplicitResult, bool, float] | None, error: str | None,
                       elapsed: float) -> None:
        result = outcome[0] if outcome is not None else None
        record: dict[str, Any] = {"memory": None, "k": None, "encoding": "explicit", "complete": True,
                                  "solve_s": round(elapsed, 4)}
        if error is not None:
            record.update(status=ERROR, complete=False, reason=error)
        elif result is None:  # stopped: at the deadline, or cancelled when the schedule was over
            deadline = not self.halt.is_set()
            self.st.explicit_timed_out = deadline
            record.update(status=TIMEOUT if deadline else None, complete=False, cancelled=not deadline)
        else:
            record.update(status=EXPLICIT, answer=explicit_answer(result.winning), supports=result.supports,
                          pairs=result.pairs)
            if outcome is not None and result.strategy is not None:
                _, ok, verify_s = outcome  # the verifier ran where the algorithm ran (the forked child)
                record.update(memory=result.strategy.memory, verified=ok, verify_s=verify_s)
                if not ok:  # an internal error: never report an unverified strategy
                    result = dataclasses.replace(result, strategy=None,
                                                 witness_note="internal error: the witness failed verification")
        self.events.put(("explicit", result, record))


def _explicit_until(pomdp: Pomdp, deadline: float,
                    halted: Callable[[], bool] = lambda: False) -> tuple[ExplicitResult, bool, float] | None:
    """The belief-support algorithm and its witness's verdict (ok, verify seconds); None when
    stopped at ``deadline`` (a ``time.monotonic()``) or by ``halted``."""
    t_start = time.process_time()
    try:
        result = explicit(pomdp, stop=lambda: halted() or time.monotonic() > deadline)
    except ExplicitStopped:
        return None
    spent = time.process_time() - t_start
    t0 = time.perf_counter()
    ok = result.strategy is not None and verify(pomdp, result.strategy).ok
    if ok and result.strategy is not None:  # the witness read as memoryless, where that wins (checked)
        for candidate in memoryless_projections(result.strategy):
            if verify(pomdp, candidate).ok:
                result = dataclasses.replace(result, strategy=candidate, witness_note=PROJECTED)
                break
    if ok and result.strategy is not None and result.strategy.memory > 1:  # fold memory states (each fold verified)
        before = result.strategy.memory
        budget = min(MERGE_MAX_S, max(MERGE_MIN_S, MERGE_FACTOR * spent), max(0.0, deadline - time.monotonic()))
        merged = merge_memory_greedy(pomdp, result.strategy, budget)
        if merged.memory < before and verify(pomdp, merged).ok:
            result = dataclasses.replace(result, strategy=merged, witness_note=f"{MERGED} {before} -> {merged.memory}")
    return result, ok, time.perf_counter() - t0


#: what a traps worker needs, imported by the zygote before it forks any
_TRAPS_MODULES = ("pysat.solvers", "pomsat.compiler.traps", "pomsat.runners.solve.traps")


def _decisive(r: SolveResult) -> bool:
    """Whether an attempt settled its size: an answer, or decided without a solver."""
    return r.answer != ANSWER_UNKNOWN or r.status in (PREPROCESS, TRIVIAL)


def _traps_available() -> bool:
    """Whether python-sat imports (the traps engine's solver): without it the schedule uses the
    encodings and solver binaries only.

    >>> isinstance(_traps_available(), bool)
    True
    """
    try:
        import pysat.solvers  # noqa: F401, PLC0415 - a dependency, but a broken install must not break the default
    except ImportError:
        return False
    return True


def _zygote(pomdp: Pomdp) -> forked.Zygote | None:
    """The copy of this process that forks the traps workers, with the model loaded; it imports the
    traps engine's modules (numpy, scipy, python-sat: about 0.3 s) in its own process, so this one
    takes the belief-support answer meanwhile. None where python-sat or ``fork`` is missing."""
    if not _traps_available():
        return None
    from pomsat.compiler.traps import PYTHON_CHAIN_PAIRS  # noqa: PLC0415 - numpy only (scipy is lazy there)

    # scipy's graphs build the chains of products over PYTHON_CHAIN_PAIRS reached pairs: loaded once
    # here, not by every worker, where memory 2 may get there
    big = 2 * pomdp.num_states > PYTHON_CHAIN_PAIRS
    return forked.Zygote.create(pomdp, preload=_TRAPS_MODULES + (("scipy.sparse.csgraph",) if big else ()))


def _traps_worker(pomdp: Pomdp, cls: StrategyClass) -> dict[str, Any]:
    """A zygote worker's job: :func:`~pomsat.runners.solve.traps.traps_search` until SIGTERM (its
    figures come back) or SIGKILL, as plain data."""
    import signal  # noqa: PLC0415 - only in the worker
    from pomsat.runners.solve.traps import traps_search  # noqa: PLC0415 - loaded before the fork

    asked: list[int] = []
    signal.signal(signal.SIGTERM, lambda _sig, _frame: asked.append(1))
    return traps_search(pomdp, cls, stop=lambda: bool(asked)).to_json(pomdp)


def _traps_in_worker(zygote: forked.Zygote, pomdp: Pomdp, cls: StrategyClass, until: Callable[[], float],
                     token: Cancel) -> "TrapsOutcome | None":
    """:func:`_traps_worker` on a core of its own until ``until()`` (a ``time.monotonic()`` the
    schedule may move) or ``token`` is cancelled, then stopped (SIGTERM: its figures come back),
    killed if it does not end within a second; None when the zygote could not start it."""
    import select  # noqa: PLC0415 - only here

    from pomsat.runners.solve.traps import TrapsOutcome  # noqa: PLC0415 - loaded before the fork

    t0 = time.monotonic()
    job = zygote.submit(_traps_worker, (cls,))
    if job is None:
        return None
    stopped_at: float | None = None
    while not select.select([job], [], [], 0.05)[0]:
        now = time.monotonic()
        if stopped_at is None and (token.cancelled or now >= until()):
            job.stop()
            stopped_at = now
        elif stopped_at is not None and now > stopped_at + 1.0:
            job.kill()
            break
    reply = job.wait()
    if reply is None or reply[0] != forked.OK:
        out = TrapsOutcome(cls, status=TIMEOUT if reply is None else ERROR,
                           reason="killed after its stop" if reply is None else f"the traps worker failed: {reply[1]}")
        out.wall_s = time.monotonic() - t0
        return out
    return TrapsOutcome.from_json(reply[1], pomdp)


def _traps(pomdp: Pomdp, cls: StrategyClass, until: Callable[[], float], token: Cancel,
           zygote: forked.Zygote | None = None) -> SolveResult:
    """The traps engine (:mod:`pomsat.runners.solve.traps`) on ``cls`` until ``until()`` (a
    ``time.monotonic()`` that may move) or until ``token`` is cancelled: in a worker of ``zygote``
    (a core of its own), else in this thread — not in a fresh child, whose start-up (numpy, scipy,
    python-sat) costs about a second, more than most of its answers here. The strategy it reports
    is verified here before it counts."""
    from pomsat.runners.solve.traps import traps_search  # noqa: PLC0415 - numpy, scipy, python-sat

    t0 = time.monotonic()
    out = _traps_in_worker(zygote, pomdp, cls, until, token) if zygote is not None else None
    if out is None:
        out = traps_search(pomdp, cls, stop=lambda: token.cancelled or time.monotonic() >= until())
    record = out.as_dict()
    if token.cancelled and out.answer == ANSWER_UNKNOWN:
        record.update(cancelled=True, stopped="solve")
    result = SolveResult(pomdp=pomdp, strategy_class=cls, encoding="traps",
                         solver={"name": out.solver, "version": None}, status=out.status, reason=out.reason,
                         cnf={"variables": out.variables, "clauses": out.base_clauses + out.clauses})
    result.attempts.append(record)
    result.times["compile_s"] += out.setup_s
    result.times["solve_s"] += time.monotonic() - t0
    if out.answer == WINNING and out.strategy is not None:
        t1 = time.perf_counter()
        verdict = verify(pomdp, out.strategy)
        result.times["verify_s"] += time.perf_counter() - t1
        record["verified"] = verdict.ok
        if verdict.ok:  # never report an unverified strategy
            result.answer, result.complete, result.verified, result.strategy = WINNING, True, True, out.strategy
    elif out.answer == NO_STRATEGY and out.complete:
        result.answer, result.complete = NO_STRATEGY, True
    return result


def _quotient_until(pomdp: Pomdp, deadline: float, halted: Callable[[], bool] = lambda: False
                    ) -> tuple[QuotientResult, bool, float] | None:
    """The memoryless abstraction refinement and its strategy's verdict (ok, verify seconds); None
    when stopped at ``deadline`` (a ``time.monotonic()``) or by ``halted``."""
    try:
        result = memoryless_quotient(pomdp, stop=lambda: halted() or time.monotonic() > deadline)
    except QuotientStopped:
        return None
    t0 = time.perf_counter()
    ok = result.strategy is not None and verify(pomdp, result.strategy).ok
    return result, ok, time.perf_counter() - t0


def solve_auto(pomdp: Pomdp, req: SolveRequest, *, max_memory: int = AUTO_MAX_MEMORY,
               registry: Registry | None = None, progress: Callable[[str], None] | None = None,
               minimize: bool | float = False, started: float | None = None) -> SolveResult:
    """Run the schedule of the module's text; ``req`` gives solver, limits and options (its classes,
    encoding and k are ignored: the schedule picks them).

    ``minimize``: False (default) bounds the narrowing by what the first answer cost; True gives
    it the whole budget; a number, that many seconds. ``started``: the ``time.monotonic()`` the
    command started at (the budget and ``first_answer_s`` count from there; default: now).
    """
    registry = registry or load_registry(req.solvers_file)
    registry.get(req.solver)  # an unknown solver is a usage error before any work
    budget = req.time_limit if req.time_limit is not None else AUTO_BUDGET_S
    schedule = _Schedule(pomdp, req, registry, progress or (lambda _msg: None), max_memory,
                         time.monotonic() if started is None else started, budget, minimize)
    return schedule.run()


def _finish(pomdp: Pomdp, st: _State, solver_name: str, certify: bool) -> SolveResult:
    """The answer from what the schedule found (with its certificate when ``certify``)."""
    ex = st.explicit
    witness = ex.strategy if ex is not None and ex.winning else None
    if st.best is not None and st.best_result is not None and (witness is None or st.best.memory <= witness.memory):
        r = st.best_result
        out = SolveResult(pomdp=pomdp, strategy_class=st.best.cls,
                          encoding="quotient" if r.encoding == "quotient" else "rank", solver=dict(r.solver),
                          answer=WINNING, complete=True, verified=True, cnf=dict(r.cnf), strategy=st.best,
                          status=r.status, reason=r.reason)
        out.memory_minimal = st.lo >= st.best.memory
    elif ex is not None and not ex.winning:
        out = SolveResult(pomdp=pomdp, strategy_class=auto_class(st.lo), encoding="explicit",
                          solver={"name": "explicit", "version": __version__}, answer=NO_STRATEGY,
                          complete=True, status=EXPLICIT,
                          reason=f"no strategy of any kind (belief-support algorithm): {ex.reason}")
    elif ex is not None and ex.strategy is not None:
        out = SolveResult(pomdp=pomdp, strategy_class=ex.strategy.cls, encoding="explicit",
                          solver={"name": "explicit", "version": __version__}, answer=WINNING, complete=True,
                          verified=True, strategy=ex.strategy, status=EXPLICIT,
                          reason=f"the belief-support algorithm's witness ({ex.witness_supports} supports)"
                                 + (", read as a memoryless strategy (verified)" if ex.witness_note == PROJECTED else "")
                                 + (f", {ex.witness_note} (each fold verified)" if ex.witness_note.startswith(MERGED) else "")
                                 + ("; no smaller strategy found by SAT"
                                    if any(a.get("encoding") != "explicit" for a in st.attempts) else ""))
        out.memory_minimal = st.lo >= ex.strategy.memory
    else:
        why = ("general strategies win, but " + ex.witness_note if ex is not None
               else "time limit reached before any attempt decided")
        out = SolveResult(pomdp=pomdp, strategy_class=auto_class(st.lo), encoding="rank",
                          solver={"name": solver_name, "version": None}, answer=ANSWER_UNKNOWN,
                          complete=False, status=TIMEOUT if st.explicit_timed_out or st.failed else None,
                          reason=f"{why}; every memory size below {st.lo} proven insufficient")
    out.times = dict(st.times)
    out.attempts = st.attempts
    out.certify = certify
    return out
