"""The repository stands on its own: nothing in it points outside the checkout.

Every reference to the semantics, the encodings, the record schema or the cluster goes to
``docs/``; the real model files the tests read are in ``tests/data/`` and the paper's figures in
``runners/data/``, so a fresh clone runs every test without a file from elsewhere. ``results/``
is history (records name the folders they were run in) and is not scanned.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: references to notes kept outside the repository (spelt so that this file does not match itself)
OUTSIDE = re.compile(r"\.\./shared|shared/(models|paper)|ste[e]ring|issue [0-9]|DESIGN\.md|FIELD-NOTE[S]")
SCANNED = (".py", ".md", ".yaml", ".yml", ".j2", ".toml", ".cfg")
SKIPPED_DIRS = {".git", "results", "__pycache__", ".pytest_cache", ".hypothesis", "build", "dist"}


def scanned_files() -> list[Path]:
    files = [ROOT / ".ci" / "run"]
    for path in ROOT.rglob("*"):
        rel = path.relative_to(ROOT)
        if any(part in SKIPPED_DIRS or part.endswith(".egg-info") for part in rel.parts):
            continue
        if path.is_file() and path.name.endswith(SCANNED):
            files.append(path)
    return sorted(f for f in files if f.is_file())


def test_no_reference_outside_the_repository() -> None:
    hits = [f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
            for path in scanned_files()
            for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits, "\n".join(hits)


def test_the_scan_sees_the_code_and_the_docs() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in scanned_files()}
    assert {"README.md", "runners/cli/main.py", "compiler/strategy/verify.py", "solvers.yaml", ".ci/run",
            "docs/README.md"} <= names


@pytest.mark.parametrize("doc", ["semantics", "encodings", "interfaces", "solvers", "records", "cluster"])
def test_every_cited_doc_exists(doc: str) -> None:
    assert (ROOT / "docs" / f"{doc}.md").is_file()


def test_docs_links_resolve() -> None:
    """Every relative link in README.md and docs/*.md names a file of the repository."""
    link = re.compile(r"\]\(([^)#:]+)(#[^)]*)?\)")
    broken = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target, _ in link.findall(page.read_text()):
            if not (page.parent / target).exists():
                broken.append(f"{page.relative_to(ROOT)} -> {target}")
    assert not broken, broken


def test_cited_doc_paths_exist() -> None:
    """Every docs page named in code or docs (docs/NAME.md) exists."""
    cited = re.compile(r"docs/([a-z0-9_-]+\.md)")
    missing = sorted({f"{path.relative_to(ROOT)}: docs/{name}"
                      for path in scanned_files()
                      for name in cited.findall(path.read_text(errors="replace"))
                      if not (ROOT / "docs" / name).is_file()})
    assert not missing, missing


def test_real_model_files_are_in_the_repository() -> None:
    data = ROOT / "tests" / "data"
    for name in ("maze.drn", "hallway.POMDP", "hallway2.POMDP", "mini-hall2.POMDP", "README.md"):
        assert (data / name).is_file(), name
        assert name == "README.md" or name in (data / "README.md").read_text()
    assert (ROOT / "runners" / "data" / "paper-tables.csv").is_file()
