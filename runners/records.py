"""Run records on disk: one JSON file per task, written atomically, plus a merged JSONL view.

Layout (docs/records.md): ``<results>/<suite>/records/<task id>.json`` is the raw data;
``<results>/<suite>/records.jsonl`` and the report's files are generated beside it. Folders of the
older flat layout (``<results>/<suite>/<task id>.json``) are still read; where a task has a record
in both places, the one in ``records/`` counts.

Concurrent writers (pool workers, SLURM array elements) never corrupt each other: a record is
written to a hidden temporary file in the same folder, fsynced, and then linked into place (which
fails if the record exists, so nothing is overwritten unless asked) or renamed over it (``force``).
A reader therefore sees either no record or a whole one; a writer killed mid-way leaves only a
hidden ``.*.tmp`` file, which readers ignore.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

from pomsat.compiler.errors import UsageError

#: the merged view of a suite's records, regenerated from the per-task files
JSONL_NAME = "records.jsonl"
#: the folder of a suite's raw records
RECORDS_DIR = "records"
RECORD_SCHEMA = 1


class RecordExists(FileExistsError):
    """The task already has a record (and ``force`` was not given)."""


def record_path(results_dir: str | os.PathLike[str], task: Any) -> Path:
    """Where a task's record is written: ``<results_dir>/<suite>/records/<task id>.json``.

    >>> from types import SimpleNamespace
    >>> record_path("results", SimpleNamespace(suite="smoke", id="m3__kissat__r1")).as_posix()
    'results/smoke/records/m3__kissat__r1.json'
    """
    return Path(results_dir) / task.suite / RECORDS_DIR / f"{task.id}.json"


def legacy_record_path(results_dir: str | os.PathLike[str], task: Any) -> Path:
    """Where the older flat layout kept it: ``<results_dir>/<suite>/<task id>.json``."""
    return Path(results_dir) / task.suite / f"{task.id}.json"


def existing_record(results_dir: str | os.PathLike[str], task: Any) -> Path | None:
    """The task's record file in either layout (``records/`` first), or None if it has none."""
    for path in (record_path(results_dir, task), legacy_record_path(results_dir, task)):
        if path.is_file():
            return path
    return None


def _tmp_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(path: Path, text: str, *, force: bool) -> None:
    """Write ``text`` to ``path`` so that readers never see a partial file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp_path(path)
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        if force:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)  # atomic and never replaces an existing file
            except FileExistsError:
                raise RecordExists(f"{path}: a record exists already (use --force to redo)") from None
        _fsync_dir(path.parent)
    finally:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass


def write_record(path: str | os.PathLike[str], record: Mapping[str, Any], force: bool = False) -> None:
    """Write one record atomically; raises :class:`RecordExists` if it exists and not ``force``."""
    write_atomic(Path(path), json.dumps(record, indent=1, sort_keys=False) + "\n", force=force)


def _read_json(path: Path) -> Any:
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except json.JSONDecodeError as exc:
        raise UsageError(f"{path}:{exc.lineno}: not a valid record ({exc.msg})") from None


def _is_record(data: Any) -> bool:
    return isinstance(data, dict) and "task" in data


def read_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    path = Path(path)
    data = _read_json(path)
    if not _is_record(data):
        raise UsageError(f"{path}: not a pomsat run record (no task id)")
    return data


def record_files(results_dir: str | os.PathLike[str]) -> list[Path]:
    """Every record file under ``results_dir`` (recursively), hidden temporary files excluded."""
    root = Path(results_dir)
    if not root.is_dir():
        raise UsageError(f"{root}: no such results folder")
    return sorted(p for p in root.rglob("*.json") if not p.name.startswith("."))


def load_records(results_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """All records under ``results_dir`` (a suite's folder, a folder of suites, or a run folder),
    sorted by suite and task id. Other JSON files (a run folder's job list) are passed over; a
    file that is not JSON at all is an error."""
    chosen: dict[tuple[str, str, str], tuple[bool, dict[str, Any]]] = {}
    for path in record_files(results_dir):
        data = _read_json(path)
        if not _is_record(data):
            continue
        in_records_dir = path.parent.name == RECORDS_DIR
        folder = path.parent.parent if in_records_dir else path.parent
        key = (str(folder), str(data.get("suite")), str(data["task"]))
        if key not in chosen or (in_records_dir and not chosen[key][0]):
            chosen[key] = (in_records_dir, data)  # records/ wins over the old flat layout
    records = [data for _, data in chosen.values()]
    return sorted(records, key=lambda r: (str(r.get("suite")), str(r["task"])))


def append_jsonl(suite_dir: Path, records: Iterable[Mapping[str, Any]]) -> None:
    """Append records to the merged view (a single writer per run: the bench parent)."""
    suite_dir.mkdir(parents=True, exist_ok=True)
    with open(suite_dir / JSONL_NAME, "a", encoding="utf-8") as fh:
        for rec in records:
            fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
        fh.flush()


def regenerate_jsonl(suite_dir: Path) -> int:
    """Rewrite ``records.jsonl`` from the per-task files, atomically (never truncated in place)."""
    records = load_records(suite_dir) if suite_dir.is_dir() else []
    text = "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in records)
    write_atomic(suite_dir / JSONL_NAME, text, force=True)
    return len(records)


def remove_tmp_of(suite_dir: Path, pids: Iterable[int]) -> int:
    """Delete the temporary files that the given (finished) writer processes left behind.

    Only named pids: a temporary file of another host's writer on a shared file system must not
    be touched while that writer may still link it into place.
    """
    removed = 0
    for pid in set(pids):
        for tmp in [*suite_dir.glob(f".*.{pid}.tmp"), *(suite_dir / RECORDS_DIR).glob(f".*.{pid}.tmp")]:
            try:
                tmp.unlink()
                removed += 1
            except FileNotFoundError:
                pass
    return removed
