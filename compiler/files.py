"""One way to write a file that readers never see half-written: :func:`write_atomic`.

A result, a record, a symbol map or a child's reply may be read while it is written (a pool
worker, a SLURM array element, a parent polling for its child's value) or left behind by a
writer that was killed. So the text goes to a hidden temporary file in the same folder, created
with ``O_CREAT | O_EXCL`` under an unpredictable name (``tempfile.mkstemp``: a symbolic link
planted at a predictable ``path.tmp`` is never written through), is fsynced, and is then renamed
over the path (``os.replace`` replaces a link itself, never its target) or linked into place
(``replace=False``: fails if the path exists, so nothing is overwritten). The folder is fsynced
after the rename. A writer killed mid-way leaves only a hidden ``.<name>.<pid>.*.tmp`` file.

Pure enough for ``compiler/``: it writes files and starts no process. Callers turn the
:class:`OSError` it raises into their own one-line errors (``records.storage_error``, a
:class:`~pomsat.compiler.errors.UsageError` naming the path).

>>> import tempfile
>>> from pathlib import Path
>>> folder = Path(tempfile.mkdtemp())
>>> write_atomic(folder / "a.json", '{"x": 1}\\n')
>>> (folder / "a.json").read_text(), sorted(p.name for p in folder.iterdir())
('{"x": 1}\\n', ['a.json'])
>>> write_atomic(folder / "a.json", "again\\n", replace=False)
Traceback (most recent call last):
FileExistsError: ...
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path: str | os.PathLike[str], data: str | bytes, *, replace: bool = True,
                 make_parents: bool = True) -> None:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` whole or not at all.

    ``replace=False``: :class:`FileExistsError` when ``path`` exists (or is a link). Any other
    :class:`OSError` of the file system (a full disk, a read-only folder) propagates after the
    temporary file is removed.
    """
    path = Path(path)
    if make_parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
        if replace:
            os.replace(tmp, path)  # replaces a symbolic link itself, never its target
            tmp = None
        else:
            os.link(tmp, path)  # atomic, and never replaces an existing file
        fsync_folder(path.parent)
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def fsync_folder(folder: str | os.PathLike[str]) -> None:
    """Flush a folder's entries (a rename or link in it) to the disk."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
