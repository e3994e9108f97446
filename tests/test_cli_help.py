"""Every option of every command says what it does in ``--help``, and the class options mean the
same in every command (one definition in runners/cli/options.py)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from pomsat.runners.cli.main import COMMANDS, build_parser

REPO = Path(__file__).resolve().parent.parent


def subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def test_every_option_of_every_command_has_help() -> None:
    commands = subparsers(build_parser())
    assert sorted(commands) == sorted(COMMANDS)
    missing = []
    for name, parser in sorted(commands.items()):
        assert parser.description or parser.format_help(), name
        for action in parser._actions:
            if action.help in (None, "", argparse.SUPPRESS) or not str(action.help).strip():
                spelled = "/".join(action.option_strings) or action.metavar or action.dest
                missing.append(f"pomsat {name} {spelled}")
    assert not missing, "options without help text:\n" + "\n".join(missing)


def test_every_command_has_a_one_line_summary() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    summaries = {choice.dest: choice.help for choice in sub._choices_actions}
    assert sorted(summaries) == sorted(COMMANDS)
    assert all(text and text.strip() for text in summaries.values()), summaries
    assert all(name in parser.format_help() for name in COMMANDS)


def test_the_listing_prints_what_the_whole_parser_prints() -> None:
    """``pomsat``, ``--help`` and a mistyped command are answered from the commands' summaries,
    without importing a command: the same text as with every command registered."""
    assert build_parser(listing=True).format_help() == build_parser().format_help()
    assert build_parser(listing=True).format_usage() == build_parser().format_usage()


def test_version_and_help_import_no_command() -> None:
    """The top level imports no command's module (nor numpy, yaml, jinja2): a command's module
    is imported when it runs, and only its own."""
    probe = ("import sys\n"
             "from pomsat.runners.cli.main import main\n"
             "for words in (['--version'], ['--help'], ['nosuchcommand']):\n"
             "    try:\n"
             "        main(words)\n"
             "    except SystemExit:\n"
             "        pass\n"
             "print(sorted(m for m in sys.modules if m.startswith('pomsat.runners.cli.commands.')\n"
             "             or m.split('.')[0] in ('numpy', 'yaml', 'jinja2', 'scipy')))\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "[]", done.stdout
    assert "invalid choice: 'nosuchcommand'" in done.stderr


def test_a_command_imports_its_own_module_only(tmp_path: Path) -> None:
    """``pomsat generate …`` registers and imports the generate command, no other."""
    probe = ("import sys\n"
             "from pomsat.runners.cli.main import main\n"
             f"code = main(['generate', 'escape:5', '-o', {str(tmp_path / 'e.yaml')!r}])\n"
             "print(code, sorted(m for m in sys.modules if m.startswith('pomsat.runners.cli.commands.')))\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "0 ['pomsat.runners.cli.commands.generate']", done.stdout


def test_class_options_are_one_definition() -> None:
    """compile and solve share the class options: --memory and the rest take the same values
    (solve alone adds --strategy auto, and there the encoding is chosen by the schedule)."""
    commands = subparsers(build_parser())

    def class_options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
        wanted = {"--strategy", "--memory", "--max-memory", "--controller", "--deterministic",
                  "--k", "--encoding", "--no-preprocess", "--no-symmetry"}
        return {a.option_strings[-1]: a for a in parser._actions if set(a.option_strings) & wanted}

    compile_, solve = class_options(commands["compile"]), class_options(commands["solve"])
    assert sorted(compile_) == sorted(solve) and len(solve) == 9
    for name in ("--memory", "--max-memory", "--controller", "--deterministic", "--k",
                 "--no-preprocess", "--no-symmetry"):
        a, b = compile_[name], solve[name]
        assert (a.dest, a.choices, a.default, a.metavar, a.type, type(a)) == \
            (b.dest, b.choices, b.default, b.metavar, b.type, type(b)), name
    assert compile_["--memory"].metavar == "N|auto"
    assert set(compile_["--strategy"].choices) <= set(solve["--strategy"].choices)
    assert compile_["--encoding"].choices == solve["--encoding"].choices


def test_compile_memory_auto_writes_one_cnf_per_size(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pomsat", "compile", "examples/paper-m3.yaml",
                           "--memory", "auto", "--max-memory", "3", "-o", str(tmp_path / "m3.cnf.gz"),
                           "--json"], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = json.loads(done.stdout)
    assert [r["class"]["memory"] for r in rows] == [1, 2, 3]
    assert [Path(r["cnf"]).name for r in rows] == ["m3.m1.cnf.gz", "m3.m2.cnf.gz", "m3.m3.cnf.gz"]
    for r in rows:
        assert Path(r["cnf"]).is_file() and Path(r["map"]).is_file()
    # the same values as solve, the same errors as solve
    for bad in ("0", "-1", "x", "auto "):
        out = subprocess.run([sys.executable, "-m", "pomsat", "compile", "examples/paper-m3.yaml",
                              "--memory", bad, "-o", str(tmp_path / "x.cnf")], capture_output=True,
                             text=True, cwd=REPO, timeout=120)
        ref = subprocess.run([sys.executable, "-m", "pomsat", "solve", "examples/paper-m3.yaml",
                              "--memory", bad], capture_output=True, text=True, cwd=REPO,
                             timeout=120)
        assert out.returncode == ref.returncode == 2, (bad, out.stderr, ref.stderr)
        assert out.stderr.replace("compile", "solve") == ref.stderr, bad
