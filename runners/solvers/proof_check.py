"""An UNSAT answer checked by someone other than the solver: a DRAT proof and an independent checker.

``--certify`` asks the solver for a text DRAT proof (``proof: drat-text`` in ``solvers.yaml``) and
hands it, with the CNF, to dratify (PyPI), a DRAT checker written independently of the solvers.
The check runs in a child process (:mod:`pomsat.runners.process.child`) under the run's limits, so a proof
too large to check in the time left is a TIMEOUT or MEMOUT like a solver run, never a hang.

The outcome is a :class:`ProofCheck`: ``VERIFIED`` (the proof derives the empty clause and every
step is RUP or RAT), ``REJECTED`` (the checker names the failing step), a limit status, or
``ERROR`` (no proof written, unreadable files). Only ``VERIFIED`` certifies; a ``REJECTED``
proof makes the answer an error, never a "no-strategy".
"""

from __future__ import annotations

import lzma
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from pomsat.compiler.errors import UsageError
from pomsat.compiler.result import ERROR, LOSING, NO_STRATEGY, UNSAT, WINNING, status_for_limit
from pomsat.runners.process.child import call_in_child
from pomsat.runners.process.executor import Limits
from pomsat.runners.solvers.registry import SolverEntry

CHECKER = "dratify"
VERIFIED = "VERIFIED"
REJECTED = "REJECTED"
#: the proof formats dratify reads (a binary DRAT proof it rejects, so pomsat never asks for one)
CHECKABLE = ("drat-text",)


@dataclass
class ProofCheck:
    """The checker's verdict on one proof, with its figures."""

    status: str
    reason: str
    proof: str
    proof_bytes: int
    check_s: float
    checker: str = CHECKER
    steps: int | None = None
    rup_steps: int | None = None
    rat_steps: int | None = None
    deletions: int | None = None

    @property
    def ok(self) -> bool:
        return self.status == VERIFIED

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["proof"] = os.path.basename(self.proof)
        out["check_s"] = round(self.check_s, 4)
        return out


def _read_text(path: str) -> str:
    """A proof as text (``.xz`` unpacked)."""
    if path.endswith(".xz"):
        with lzma.open(path, "rt", encoding="ascii", errors="replace") as fh:
            return fh.read()
    with open(path, encoding="ascii", errors="replace") as fh:
        return fh.read()


def check_drat(cnf: str, proof: str) -> dict[str, Any]:
    """Check the text DRAT ``proof`` of ``cnf`` with dratify, in this process (the child's side).

    Either file may be compressed (``.xz``; the CNF also ``.gz``/``.bz2``).

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "f.cnf").write_text("p cnf 1 2\\n1 0\\n-1 0\\n")
    >>> _ = (d / "f.drat").write_text("0\\n")
    >>> check_drat(str(d / "f.cnf"), str(d / "f.drat"))["ok"]
    True
    """
    import dratify  # noqa: PLC0415  (loaded only when a proof is checked)

    started = time.perf_counter()
    from pomsat.compiler.cnfcheck import open_cnf  # noqa: PLC0415 - numpy, only when a proof is checked

    with open_cnf(cnf) as fh:
        formula = dratify.parse_dimacs(fh.read().decode("ascii", errors="replace"))
    try:
        result = dratify.check_proof(formula, dratify.parse_proof(_read_text(proof)))
    except ValueError as exc:  # a step that does not fit the formula (or is no DRAT at all)
        return {"ok": False, "reason": f"not a proof of this formula: {exc}", "steps": None, "rup_steps": None,
                "rat_steps": None, "deletions": None, "failed_step": None, "check_s": time.perf_counter() - started}
    return {"ok": bool(result.ok), "reason": str(result.reason), "steps": result.steps,
            "rup_steps": result.rup_steps, "rat_steps": result.rat_steps, "deletions": result.deletions,
            "failed_step": result.failed_step, "check_s": time.perf_counter() - started}


def checker_version() -> str:
    """``dratify X.Y.Z`` (or just ``dratify`` if its metadata is missing)."""
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415  (standard library, needed only here)

    try:
        return f"{CHECKER} {version(CHECKER)}"
    except PackageNotFoundError:
        return CHECKER


def require_checker() -> None:
    """A UsageError if dratify cannot be imported (``--certify`` needs it)."""
    try:
        import dratify  # noqa: F401,PLC0415
    except ImportError:
        raise UsageError("--certify needs the DRAT checker dratify (pip install dratify)") from None


def check_proof_file(cnf: str | os.PathLike[str], proof: str | os.PathLike[str], limits: Limits | None,
                     workdir: str | os.PathLike[str]) -> ProofCheck:
    """Check ``proof`` against ``cnf`` in a child process under ``limits``; files in ``workdir``.

    ``limits`` None: no time was left for the check (a TIMEOUT, the checker is not started).
    """
    cnf_s, proof_s = os.fspath(cnf), os.fspath(proof)
    if not os.path.isfile(proof_s):
        return ProofCheck(ERROR, "no proof file was written", proof_s, 0, 0.0, checker_version())
    size = os.path.getsize(proof_s)
    if limits is None:
        return ProofCheck(status_for_limit("time"), "no time left to check the proof", proof_s, size, 0.0,
                          checker_version())
    call = call_in_child(check_drat, {"cnf": cnf_s, "proof": proof_s}, limits, Path(workdir), name="drat-check")
    out = call.outcome
    if out.limit is not None:
        return ProofCheck(status_for_limit(out.limit), f"proof check stopped at its {out.limit} limit",
                          proof_s, size, out.wall_s, checker_version())
    if not call.returned or not isinstance(call.value, dict):
        why = call.error or (f"killed by signal {out.signal}" if out.signal else f"exit code {out.returncode}")
        return ProofCheck(ERROR, f"proof checker failed: {why}", proof_s, size, out.wall_s, checker_version())
    v = call.value
    return ProofCheck(VERIFIED if v["ok"] else REJECTED, v["reason"], proof_s, size, float(v["check_s"]),
                      checker_version(), steps=v["steps"], rup_steps=v["rup_steps"], rat_steps=v["rat_steps"],
                      deletions=v["deletions"])


def check_limits(time_left: float | None, mem_mb: float | None) -> Limits | None:
    """The limits of a proof check: what is left of the run's time budget, the run's memory limit.

    None if the budget is already spent (the check is then a TIMEOUT without running).

    >>> check_limits(None, None).wall_s is None, check_limits(0.0, None)
    (True, None)
    """
    if time_left is not None and time_left <= 0:
        return None
    return Limits(time_s=time_left, mem_mb=mem_mb)


def require_proofs(entry: SolverEntry, registry: Iterable[SolverEntry]) -> None:
    """A UsageError unless ``entry`` writes a proof the checker reads (and the checker is installed)."""
    if entry.proof not in CHECKABLE:
        able = ", ".join(e.name for e in registry if e.proof in CHECKABLE) or "none"
        raise UsageError(f"--certify: solver {entry.name!r} writes no proof the checker reads "
                         f"(proof: {entry.proof}; solvers that do: {able})")
    require_checker()


def certificate(answer: str, status: str | None, attempts: Sequence[Mapping[str, Any]],
                fingerprint: str) -> dict[str, Any]:
    """What a solve answer's certificate is, and whether it holds (``certified``).

    A winning answer's certificate is its verified strategy (written with the model's
    ``fingerprint``, ``pomsat verify`` re-checks it); a no-strategy answer's is one checked DRAT
    proof per complete UNSAT attempt of the search (not of the memoryless pass before it, which
    never answers no). Anything else (an answer decided by preprocessing or by the explicit
    algorithm, or no answer) is not certified; ``--certify`` switches preprocessing off so that
    a "no" of a class search always comes with its proofs.

    >>> certificate("winning", "SAT", [], "abc")["kind"]
    'strategy'
    >>> ok = {"status": "UNSAT", "complete": True, "proof_check": {"status": "VERIFIED"}}
    >>> certificate("no-strategy", "UNSAT", [ok], "abc")["certified"]
    True
    >>> certificate("no-strategy", "PREPROCESS", [], "abc")["certified"]
    False
    """
    proofs = [dict(a["proof_check"], memory=a.get("memory"), k=a.get("k"))
              for a in attempts if a.get("proof_check")]
    out: dict[str, Any] = {"kind": None, "certified": False, "fingerprint": fingerprint,
                           "checker": checker_version(), "proofs": proofs}
    if answer == WINNING:
        out.update(kind="strategy", certified=True,
                   reason="the strategy, verified on the product chain; pomsat verify re-checks it")
        return out
    if answer == NO_STRATEGY and status == UNSAT:
        # the memoryless pass before a μ-memory search never answers no-strategy (runners/solve/prepass.py):
        # its UNSAT is no part of what the answer rests on
        needed = [a for a in attempts if a.get("status") == UNSAT and a.get("complete") and not a.get("prepass")]
        ok = bool(needed) and all((a.get("proof_check") or {}).get("status") == VERIFIED for a in needed)
        out.update(kind="drat", certified=ok,
                   reason="every complete UNSAT attempt's DRAT proof checked" if ok
                   else "a complete UNSAT attempt has no checked proof")
        return out
    out["reason"] = (f"answer {answer} decided by {status}, no SAT proof" if answer in (NO_STRATEGY, LOSING)
                     else f"no certificate for answer {answer}")
    return out
