"""compiler.cnfcheck: streaming reads, model checks and the strict competition-format check."""

from __future__ import annotations

import bz2
import gzip
import lzma
import random
from pathlib import Path

import pytest

from pomsat.compiler import cnfcheck
from pomsat.compiler.cnfcheck import check_model, check_model_detail, iter_clauses, read_header, strict_check


def write(path: Path, text: str) -> Path:
    path.write_bytes(text.encode())
    return path


def compress(path: Path, suffix: str) -> Path:
    data = path.read_bytes()
    out = path.with_name(path.name + "." + suffix)
    opener = {"gz": gzip.open, "xz": lzma.open, "bz2": bz2.open}[suffix]
    with opener(out, "wb") as f:
        f.write(data)
    return out


def naive_clauses(text: str) -> list[list[int]]:
    body = [l for l in text.splitlines() if l.strip() and not l.lstrip().startswith(("c", "p"))]
    nums = [int(t) for l in body for t in l.split()]
    out, cur = [], []
    for n in nums:
        if n == 0:
            out.append(cur)
            cur = []
        else:
            cur.append(n)
    return out


def random_cnf(rng: random.Random, nvars: int, nclauses: int) -> str:
    lines = ["c random", f"p cnf {nvars} {nclauses}"]
    for _ in range(nclauses):
        width = rng.randint(0, 5)
        lines.append(" ".join(str(rng.choice((-1, 1)) * rng.randint(1, nvars)) for _ in range(width)) + (" 0" if width else "0"))
    return "\n".join(lines) + "\n"


@pytest.fixture
def tiny_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks of a few bytes, so that clauses and lines straddle chunk boundaries."""
    monkeypatch.setattr(cnfcheck, "CHUNK", 7)


class TestReading:
    TEXT = "c a comment\nc another\np cnf 5 4\n1 -2 0\n3\n  4 -5 0\nc inside\n-1\t2 0\n0\n"

    @pytest.mark.parametrize("suffix", [None, "gz", "xz", "bz2"])
    def test_iter_clauses_lenient_and_compressed(self, tmp_path: Path, suffix: str | None) -> None:
        path = write(tmp_path / "f.cnf", self.TEXT)
        if suffix:
            path = compress(path, suffix)
        assert list(iter_clauses(path)) == [[1, -2], [3, 4, -5], [-1, 2], []]
        assert read_header(path) == (5, 4)

    def test_percent_end_marker_and_missing_final_zero(self, tmp_path: Path) -> None:
        assert list(iter_clauses(write(tmp_path / "a.cnf", "p cnf 2 1\n1 2 0\n%\n0\n"))) == [[1, 2]]
        assert list(iter_clauses(write(tmp_path / "b.cnf", "p cnf 2 2\n1 2 0\n-1"))) == [[1, 2], [-1]]

    def test_missing_header(self, tmp_path: Path) -> None:
        with pytest.raises(ValueError, match="header"):
            read_header(write(tmp_path / "h.cnf", "c only\n1 2 0\n"))
        with pytest.raises(ValueError, match="header"):
            list(iter_clauses(write(tmp_path / "h2.cnf", "p cnf x 2\n")))

    def test_random_files_across_chunk_boundaries(self, tmp_path: Path, tiny_chunks: None) -> None:
        rng = random.Random(7)
        for i in range(30):
            text = random_cnf(rng, rng.randint(1, 9), rng.randint(0, 25))
            path = write(tmp_path / f"r{i}.cnf", text)
            assert list(iter_clauses(path)) == naive_clauses(text)


class TestModelCheck:
    TEXT = "p cnf 4 3\n1 2 0\n-1 3 0\n-3 4 -2 0\n"

    def test_satisfying_model(self, tmp_path: Path) -> None:
        path = write(tmp_path / "m.cnf", self.TEXT)
        assert check_model(path, [1, -2, 3, 4]) is None
        assert check_model_detail(path, [1, -2, 3, 4]).ok

    def test_first_falsified_clause(self, tmp_path: Path) -> None:
        path = write(tmp_path / "m.cnf", self.TEXT)
        assert check_model(path, [1, 2, -3, 4]) == 1
        detail = check_model_detail(path, [1, 2, -3, 4])
        assert (detail.falsified, detail.clause, detail.incomplete) == (1, (-1, 3), False)
        assert "clause 2 of 3" in detail.describe()

    def test_unassigned_variables_count_as_false_and_are_reported(self, tmp_path: Path) -> None:
        path = write(tmp_path / "m.cnf", self.TEXT)
        assert check_model(path, [2, 3, 4]) is None  # a partial model that satisfies every clause
        detail = check_model_detail(path, [1, -2])  # 3 unassigned: clause 2 falsified
        assert (detail.falsified, detail.incomplete) == (1, True)
        assert "incomplete" in detail.describe()

    def test_contradictory_model(self, tmp_path: Path) -> None:
        path = write(tmp_path / "m.cnf", self.TEXT)
        assert check_model_detail(path, [1, 2, 3, -3, 4]).contradiction == 3
        with pytest.raises(ValueError, match="both true and false"):
            check_model(path, [1, 2, 3, -3, 4])

    def test_empty_clause_is_falsified(self, tmp_path: Path) -> None:
        path = write(tmp_path / "e.cnf", "p cnf 1 2\n1 0\n0\n")
        assert check_model(path, [1]) == 1

    def test_literal_outside_header(self, tmp_path: Path) -> None:
        path = write(tmp_path / "o.cnf", "p cnf 2 1\n1 3 0\n")
        with pytest.raises(ValueError, match="outside"):
            check_model(path, [1, 2])

    @pytest.mark.parametrize("suffix", ["gz", "xz"])
    def test_compressed(self, tmp_path: Path, suffix: str) -> None:
        path = compress(write(tmp_path / "m.cnf", self.TEXT), suffix)
        assert check_model(path, [1, 2, -3, 4]) == 1

    def test_agrees_with_naive_evaluation_across_chunks(self, tmp_path: Path, tiny_chunks: None) -> None:
        rng = random.Random(11)
        for i in range(60):
            nvars = rng.randint(1, 8)
            text = random_cnf(rng, nvars, rng.randint(0, 20))
            path = write(tmp_path / f"r{i}.cnf", text)
            model = [v if rng.random() < 0.5 else -v for v in range(1, nvars + 1) if rng.random() < 0.9]
            truth = set(model)
            expected = next((j for j, c in enumerate(naive_clauses(text)) if not truth & set(c)), None)
            assert check_model(path, model) == expected


class TestStrict:
    def test_valid_file(self, tmp_path: Path) -> None:
        path = write(tmp_path / "ok.cnf", "c comment\nc\np cnf 3 4\n1 -2 0\n-3 0\n0\n3 2 1 0\n")
        assert strict_check(path) == (3, 4)

    def test_no_final_newline_and_zero_variables(self, tmp_path: Path) -> None:
        assert strict_check(write(tmp_path / "a.cnf", "p cnf 2 1\n1 -2 0")) == (2, 1)
        assert strict_check(write(tmp_path / "b.cnf", "p cnf 0 0\n")) == (0, 0)
        assert strict_check(write(tmp_path / "c.cnf", "p cnf 0 1\n0\n")) == (0, 1)

    @pytest.mark.parametrize("suffix", ["gz", "xz"])
    def test_compressed(self, tmp_path: Path, suffix: str) -> None:
        path = compress(write(tmp_path / "ok.cnf", "p cnf 2 2\n1 2 0\n-1 0\n"), suffix)
        assert strict_check(path) == (2, 2)

    @pytest.mark.parametrize("text,line,fragment", [
        ("1 2 0\np cnf 2 1\n", 1, "before any clause"),
        ("c x\n\np cnf 2 1\n1 0\n", 2, "before any clause"),
        ("p cnf 2  1\n1 0\n", 1, "exactly 'p cnf"),
        ("p cnf 2 1 \n1 0\n", 1, "exactly 'p cnf"),
        ("p  cnf 2 1\n1 0\n", 1, "exactly 'p cnf"),
        ("p cnf 02 1\n1 0\n", 1, "exactly 'p cnf"),
        ("c only comments\n", 1, "no 'p cnf"),
        ("p cnf 2 2\n1 0\n\n2 0\n", 3, "empty line"),
        ("p cnf 2 2\n1 0\n  \n2 0\n", 3, "blank line"),
        ("p cnf 2 2\n1 0\nc late comment\n2 0\n", 3, "comment after the header"),
        ("p cnf 2 1\n1 3 0\n", 2, "literal 3 outside"),
        ("p cnf 2 1\n-3 1 0\n", 2, "literal -3 outside"),
        ("p cnf 12 1\n1 13 0\n", 2, "literal 13 outside"),
        ("p cnf 2 1\n1 -0 0\n", 2, "not a literal"),
        ("p cnf 2 1\n01 0\n", 2, "not a literal"),
        ("p cnf 2 1\n1 x 0\n", 2, "not a literal"),
        ("p cnf 2 1\n1  2 0\n", 2, "single spaces"),
        ("p cnf 2 1\n1\t2 0\n", 2, "single spaces"),
        ("p cnf 2 1\n 1 2 0\n", 2, "leading or trailing"),
        ("p cnf 2 1\n1 2 0 \n", 2, "leading or trailing"),
        ("p cnf 2 1\n1 2 0\r\n", 2, "carriage return"),
        ("p cnf 2 1\n1\n2 0\n", 2, "does not end in 0"),
        ("p cnf 2 2\n1 0 2 0\n", 2, "more than one clause"),
        ("p cnf 2 3\n1 0\n2 0\n", 3, "2 clauses but the header says 3"),
        ("p cnf 2 1\n1 0\n2 0\n", 3, "more than the header's 1 clauses"),
        ("p cnf 2 1\n1 0\n%\n0\n", 3, "more than the header's 1 clauses"),
        ("p cnf 2 1\n1 0\n\n", 3, "more than the header's 1 clauses"),
    ])
    def test_deviations_name_the_line(self, tmp_path: Path, text: str, line: int, fragment: str) -> None:
        path = write(tmp_path / "bad.cnf", text)
        with pytest.raises(ValueError) as info:
            strict_check(path)
        message = str(info.value)
        assert message.startswith(f"{path}:{line}:"), message
        assert fragment in message

    def test_line_numbers_across_chunks(self, tmp_path: Path, tiny_chunks: None) -> None:
        clauses = [f"{i % 9 + 1} -{(i * 7) % 9 + 1} 0" for i in range(40)]
        good = "c x\np cnf 9 40\n" + "\n".join(clauses) + "\n"
        assert strict_check(write(tmp_path / "g.cnf", good)) == (9, 40)
        clauses[23] = "1 10 0"
        bad = "c x\np cnf 9 40\n" + "\n".join(clauses) + "\n"
        with pytest.raises(ValueError, match=r":26: literal 10 outside"):
            strict_check(write(tmp_path / "b.cnf", bad))

    def test_random_valid_files_pass(self, tmp_path: Path, tiny_chunks: None) -> None:
        rng = random.Random(3)
        for i in range(20):
            nvars, n = rng.randint(1, 30), rng.randint(0, 30)
            text = random_cnf(rng, nvars, n)
            assert strict_check(write(tmp_path / f"r{i}.cnf", text)) == (nvars, n)


def test_large_file_is_fast(tmp_path: Path) -> None:
    """200k clauses over 50k variables: strict check and a full model check in a few seconds."""
    rng = random.Random(5)
    nvars, n = 50_000, 200_000
    lines = [f"p cnf {nvars} {n}"]
    for _ in range(n):
        # every clause has a positive literal, so the all-true model satisfies it
        lits = [rng.randint(1, nvars)] + [rng.choice((-1, 1)) * rng.randint(1, nvars) for _ in range(2)]
        lines.append(" ".join(map(str, lits)) + " 0")
    path = write(tmp_path / "big.cnf", "\n".join(lines) + "\n")
    assert strict_check(path) == (nvars, n)
    assert check_model(path, range(1, nvars + 1)) is None
    assert check_model(path, [-v for v in range(1, nvars + 1)]) is not None


def test_the_model_check_stops_when_asked(tmp_path: Path) -> None:
    """The check asks ``stop`` between chunks of clauses (the caller's deadline) and gives up."""
    from pomsat.compiler.errors import Stopped

    cnf = tmp_path / "f.cnf"
    cnf.write_text("p cnf 2 2\n1 2 0\n-1 2 0\n")
    assert check_model_detail(cnf, [1, 2], stop=lambda: False).ok
    with pytest.raises(Stopped, match="checking the model"):
        check_model_detail(cnf, [1, 2], stop=lambda: True)
