"""Output files and folders of a command, checked before the work starts.

An answer that took minutes must not be lost to a typo in an output path (``solve
--export-chain /missing/x.drn`` printed a traceback after solving). So each command checks its
outputs first (:func:`check_output_file`, :func:`output_folder`: bad ones are one line and exit
2), by *trying*: a probe file is created and removed in the folder (``os.access`` says yes to
root on a read-only mount). A write that still fails afterwards (the disk filled up meanwhile)
comes after the answer is printed, as one line and exit 1 (:func:`write_after`).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

from pomsat.compiler.errors import PomsatError, UsageError
from pomsat.compiler.text import one_line


def _probe(folder: Path, option: str, path: str | os.PathLike[str]) -> None:
    """A UsageError unless a file can be created in ``folder`` (created and removed at once)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".pomsat-probe-", dir=folder)
    except OSError as exc:
        raise UsageError(f"{option} {os.fspath(path)}: cannot write in {folder}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(name)


def check_output_file(option: str, path: str | os.PathLike[str] | None) -> Path | None:
    """``path`` (None: the option was not given) if a file can be written there; else a UsageError.

    The folder must exist (it is not created: a misspelt folder is more likely than a wish for a
    new one), must not be a file, and must take a new file; ``path`` must not be a folder.

    >>> check_output_file("--strategy-out", "/no/such/folder/s.yaml")
    Traceback (most recent call last):
    ...
    pomsat.compiler.errors.UsageError: --strategy-out /no/such/folder/s.yaml: no such folder /no/such/folder
    """
    if path is None:
        return None
    out = Path(path)
    parent = out.parent
    if out.is_dir():
        raise UsageError(f"{option} {out}: is a folder, not a file name")
    if not parent.exists():
        raise UsageError(f"{option} {out}: no such folder {parent}")
    if not parent.is_dir():
        raise UsageError(f"{option} {out}: {parent} is a file, not a folder")
    _probe(parent, option, out)
    if out.exists():
        try:
            with open(out, "ab"):  # opened for appending, nothing written: the file is unchanged
                pass
        except OSError as exc:
            raise UsageError(f"{option} {out}: cannot write: {exc.strerror or exc}") from None
    return out


def output_folder(option: str, path: str | os.PathLike[str]) -> Path:
    """The folder ``path``, created if missing, where files can be written; else a UsageError.

    >>> import tempfile; f = tempfile.NamedTemporaryFile()
    >>> output_folder("--workdir", f.name)
    Traceback (most recent call last):
    ...
    pomsat.compiler.errors.UsageError: --workdir ...: is a file, not a folder
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {out}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file on the way (NotADirectoryError), a read-only mount, ...
        raise UsageError(f"{option} {out}: cannot create the folder: {exc.strerror or exc}") from None
    _probe(out, option, out)
    return out


def write_after(what: str, write: Callable[[], object]) -> bool:
    """Run ``write`` after the answer is out; a failure is one line on stderr (False: exit 1).

    For the write that fails although :func:`check_output_file` passed (a full disk, a folder
    removed meanwhile): the answer has been printed already, so it is not lost.
    """
    try:
        write()
    except (OSError, PomsatError) as exc:
        detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        print(f"pomsat: error: {what}: {one_line(detail)}", file=sys.stderr)
        return False
    return True
