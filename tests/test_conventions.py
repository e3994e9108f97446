"""Output conventions: every way a solver's output can be right, incomplete or untrustworthy."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pomsat.compiler.errors import UsageError
from pomsat.compiler.result import SAT, UNKNOWN, UNSAT
from pomsat.runners.solvers.conventions import PARSERS, Parsed, _literals, literal_array, parse


def comp(stdout: str, rc: int) -> Parsed:
    return parse("competition", stdout, None, rc)


def mini(stdout: str, result: str | None, rc: int) -> Parsed:
    return parse("minisat", stdout, result, rc)


class TestCompetition:
    def test_sat_with_model_over_several_lines(self) -> None:
        p = comp("c hello\ns SATISFIABLE\nv 1 -2\nv 3 -4 0\n", 10)
        assert (p.answer, p.assignment.tolist(), p.error) == (SAT, [1, -2, 3, -4], None)

    def test_unsat(self) -> None:
        assert comp("c x\ns UNSATISFIABLE\n", 20) == Parsed(UNSAT)

    @pytest.mark.parametrize("word", ["UNKNOWN", "INDETERMINATE"])
    def test_unknown_words(self, word: str) -> None:
        # cryptominisat exits 15 with s INDETERMINATE at its own limit
        assert comp(f"s {word}\n", 15).answer == UNKNOWN
        assert comp(f"s {word}\n", 0) == Parsed(UNKNOWN)

    def test_no_s_line_exit_0_is_unknown(self) -> None:
        assert comp("c UNKNOWN\n", 0) == Parsed(UNKNOWN)  # cadical at its -t limit
        assert comp("", 0) == Parsed(UNKNOWN)

    def test_no_s_line_after_a_signal_is_no_answer(self) -> None:
        assert comp("c caught signal\n", -15) == Parsed(None)

    @pytest.mark.parametrize("stdout,rc,fragment", [
        ("s SATISFIABLE\nv 1 0\n", 20, "exit code 20"),
        ("s UNSATISFIABLE\n", 10, "exit code 10"),
        ("s UNKNOWN\n", 10, "exit code 10"),
        ("s SATISFIABLE\nv 1 0\n", 3, "exit code 3"),
        ("c nothing\n", 10, "no s line"),
        ("c nothing\n", 1, "exit code 1"),
        ("hello world\n", 0, "not a c, s or v line"),
        ("t.cnf.xz:1: missing or invalid header\n", 0, "not a c, s or v line"),  # picosat on .xz
        ("s SATISFIABLE\ns UNSATISFIABLE\n", 10, "2 solution lines"),
        ("s SATISFIABLE\ns SATISFIABLE\nv 1 0\n", 10, "2 solution lines"),
        ("s MAYBE\n", 0, "unknown solution line"),
        ("s SATISFIABLE\nv 1 x 0\n", 10, "not a literal"),
        ("s SATISFIABLE\nv 1 2\n", 10, "not terminated"),
        ("s SATISFIABLE\nv 1 0 2\n", 10, "after the model's final 0"),
        ("s SATISFIABLE\nv 1 0\nv 2 0\n", 10, "after the model's final 0"),
        ("s SATISFIABLE\nv 1 -1 0\n", 10, "both true and false"),
        ("s UNSATISFIABLE\nv 1 0\n", 20, "value lines"),
        ("v 1 0\n", 0, "without a solution line"),
    ])
    def test_untrustworthy_output_is_an_error(self, stdout: str, rc: int, fragment: str) -> None:
        p = comp(stdout, rc)
        assert p.error is not None and fragment in p.error
        assert p.assignment is None

    def test_sat_without_model(self) -> None:
        assert comp("s SATISFIABLE\n", 10) == Parsed(SAT, None)

    def test_sat_before_a_signal_keeps_the_answer(self) -> None:
        p = comp("s SATISFIABLE\nv 1 0\n", -2)
        assert (p.answer, p.assignment.tolist(), p.error) == (SAT, [1], None)

    def test_empty_model(self) -> None:
        p = comp("s SATISFIABLE\nv 0\n", 10)
        assert (p.answer, p.assignment.tolist(), p.error) == (SAT, [], None)


class TestMinisat:
    def test_sat(self) -> None:
        p = mini("WARNING: ...\nSATISFIABLE\n", "SAT\n1 -2 3 0\n", 10)
        assert (p.answer, p.assignment.tolist(), p.error) == (SAT, [1, -2, 3], None)

    def test_unsat_and_indet(self) -> None:
        assert mini("UNSATISFIABLE\n", "UNSAT\n", 20) == Parsed(UNSAT)
        assert mini("INDETERMINATE\n", "INDET\n", 0) == Parsed(UNKNOWN)
        assert mini("", "INDET\n", 0) == Parsed(UNKNOWN)  # after SIGINT, stdout may be empty

    def test_killed_silently(self) -> None:
        assert mini("", "", -15) == Parsed(None)  # minisat dies silent on SIGTERM
        assert mini("", None, -9) == Parsed(None)

    @pytest.mark.parametrize("stdout,result,rc,fragment", [
        ("", "", 0, "empty or missing result file"),
        ("PARSE ERROR! Unexpected char\n", None, 3, "exit code 3"),
        ("SATISFIABLE\n", "UNSAT\n", 20, "stdout says SAT"),
        ("SATISFIABLE\nUNSATISFIABLE\n", "SAT\n1 0\n", 10, "stdout says"),
        ("", "SAT\n1 -2 0\n", 20, "exit code 20"),
        ("", "INDET\n", 10, "exit code 10"),
        ("", "MAYBE\n", 0, "not SAT/UNSAT/INDET"),
        ("", "SAT\n1 2\n", 10, "ending in 0"),
        ("", "SAT\n1 x 0\n", 10, "not a literal"),
        ("", "SAT\n2 -2 0\n", 10, "both true and false"),
        ("", "UNSAT\n1 0\n", 20, "literals in the result file"),
    ])
    def test_untrustworthy_output_is_an_error(self, stdout: str, result: str | None, rc: int,
                                              fragment: str) -> None:
        p = mini(stdout, result, rc)
        assert p.error is not None and fragment in p.error


def test_conventions_are_keyed_by_convention_name() -> None:
    assert set(PARSERS) >= {"competition", "minisat"}
    with pytest.raises(UsageError, match="unknown output convention 'nope'"):
        parse("nope", "", None, 0)


# -- the numpy reading of models against the token-by-token one --------------------------------
_TOKEN = st.one_of(st.integers(-10**6, 10**6).map(str),
                   st.sampled_from(["+5", "01", "-0", "--1", "1-2", "1_0", "x", "1" * 19, "\u0663", "0"]))


@settings(max_examples=300, deadline=None)
@given(st.lists(_TOKEN, max_size=12), st.lists(st.sampled_from([" ", "  ", "\t", "\n", " \r\n"]), min_size=12, max_size=12),
       st.one_of(st.none(), st.integers(1, 10**6)))
def test_literal_array_reads_exactly_what_the_strict_reader_reads(tokens: list[str], seps: list[str],
                                                                   max_var: int | None) -> None:
    text = "".join(t + s for t, s in zip(tokens, seps))
    try:
        expected = _literals(text.split(), "here", max_var)
    except ValueError:
        expected = None
    got = literal_array(text, max_var)
    assert (None if got is None else got.tolist()) == expected


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(1, 40), min_size=1, max_size=30, unique=True), st.integers(1, 6), st.data())
def test_models_read_the_same_in_both_conventions(variables: list[int], per_line: int, data: st.DataObject) -> None:
    model = [v if data.draw(st.booleans()) else -v for v in variables]
    lines = [" ".join(map(str, model[i:i + per_line])) for i in range(0, len(model), per_line)]
    comp_out = "s SATISFIABLE\n" + "".join(f"v {line}\n" for line in lines) + "v 0\n"
    mini_out = "SAT\n" + " ".join(map(str, model)) + " 0\n"
    for parsed in (parse("competition", comp_out, None, 10, max_var=40), parse("minisat", "", mini_out, 10, max_var=40)):
        assert parsed.error is None and parsed.assignment.tolist() == model


def test_a_bad_value_line_is_named_even_when_a_later_line_is_bad_too() -> None:
    p = comp("s SATISFIABLE\nv 1 x 0\nnonsense\n", 10)
    assert p.error == "stdout line 2: not a literal: 'x'"


def test_too_much_value_text_is_stopped_where_it_passes_the_cnf() -> None:
    out = "s SATISFIABLE\n" + "v 1 2 3 4 5 6 7 8 9\n" * 1000 + "v 0\n"
    p = parse("competition", out, None, 10, max_var=9)
    assert p.error == "stdout line 3: more literals than the CNF's 9 variables"
