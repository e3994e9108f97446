"""results/README.md is the one index of results/: it lists every folder there and nothing else,
nothing lies loose beside it, and no run's claim files (``.claims/``, per machine) are committed."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"


def listed_folders() -> set[str]:
    """The folders the index table names in its first column (``[name/](...)``)."""
    table = [line for line in (RESULTS / "README.md").read_text().splitlines() if line.startswith("| [")]
    return {m.group(1) for line in table for m in [re.match(r"\| \[([^\]/]+)/\]", line)] if m}


def test_every_results_folder_is_in_the_index() -> None:
    folders = {p.name for p in RESULTS.iterdir() if p.is_dir() and not p.name.startswith(".")}
    assert folders - listed_folders() == set(), "folders of results/ missing from results/README.md"


def test_every_listed_folder_exists() -> None:
    assert {name for name in listed_folders() if not (RESULTS / name).is_dir()} == set()


def test_the_index_links_resolve() -> None:
    text = (RESULTS / "README.md").read_text()
    targets = {t.split("#")[0] for t in re.findall(r"\]\(([^)\s]+)\)", text) if "://" not in t}
    assert sorted(t for t in targets if t and not (RESULTS / t).exists()) == []


def _tracked(*args: str) -> list[str]:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", *args], capture_output=True, text=True,
                             check=True, timeout=60)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return out.stdout.splitlines()


def test_nothing_loose_at_the_top_of_results() -> None:
    loose = [p for p in _tracked("results") if p.count("/") == 1 and p != "results/README.md"]
    assert loose == [], "a benchmark's output belongs in a folder of its own, listed in results/README.md"


def test_no_claim_files_are_committed() -> None:
    assert [p for p in _tracked("results") if "/.claims/" in p] == []
