"""The run folder of a SLURM array run: its layout, its manifest and its submission log.

``pomsat array`` writes it, every array element (``pomsat task``) reads it, ``pomsat collect``
reads it and ``pomsat array RUN_DIR --resubmit`` appends to it::

    RUN_DIR/manifest.jsonl   one task a line: {"index": i, **Task.as_dict()}
    RUN_DIR/suite.yaml       a copy of the suite file, for the record
    RUN_DIR/job_<n>.sbatch   one script per array (several when the suite exceeds MaxArraySize;
                             resubmissions add job_<n>.sbatch with the next free n)
    RUN_DIR/array.json       submission options (partition, account, max parallel, interpreter,
                             tasks per element, passed-through sbatch options)
    RUN_DIR/jobs.json        every submission: job id, script, manifest indices, time (append only);
                             packed arrays also list each element's manifest indices
    RUN_DIR/logs/            %A_%a.out / %A_%a.err of each element
    RUN_DIR/records/         <task id>.json, one record per task, written atomically
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments.records import write_atomic
from pomsat.runners.experiments.suite import Task

MANIFEST = "manifest.jsonl"
SUITE_COPY = "suite.yaml"
JOBS = "jobs.json"
OPTIONS = "array.json"


@dataclass(frozen=True)
class RunDir:
    """Paths inside one run folder (always absolute)."""

    path: Path

    @staticmethod
    def at(path: str | os.PathLike[str]) -> "RunDir":
        return RunDir(Path(path).expanduser().absolute())

    @property
    def manifest(self) -> Path:
        return self.path / MANIFEST

    @property
    def suite_copy(self) -> Path:
        return self.path / SUITE_COPY

    @property
    def jobs_file(self) -> Path:
        return self.path / JOBS

    @property
    def logs(self) -> Path:
        return self.path / "logs"

    @property
    def records(self) -> Path:
        return self.path / "records"

    @property
    def options_file(self) -> Path:
        return self.path / OPTIONS

    def record(self, task: Task) -> Path:
        """Where the array element of ``task`` writes its record."""
        return self.records / f"{task.id}.json"

    def script(self, part: int) -> Path:
        return self.path / f"job_{part}.sbatch"

    def next_script_number(self) -> int:
        """The first n such that ``job_<n>.sbatch`` does not exist yet."""
        n = 0
        while self.script(n).exists():
            n += 1
        return n

    def is_run_dir(self) -> bool:
        return self.manifest.is_file()

    # -- manifest ------------------------------------------------------------------------------
    def write_manifest(self, tasks: Sequence[Task]) -> None:
        lines = [json.dumps({"index": i, **task.as_dict()}, sort_keys=True) for i, task in
                 enumerate(tasks)]
        write_atomic(self.manifest, "".join(line + "\n" for line in lines), force=True)

    def read_manifest(self) -> list[Task]:
        """The tasks in manifest order; a UsageError when the folder is not a run folder."""
        if not self.is_run_dir():
            raise UsageError(f"{self.path}: not a run folder (no {MANIFEST}; "
                             "create one with `pomsat array SUITE --out RUN_DIR`)")
        try:
            text = self.manifest.read_text(encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"{self.manifest}: cannot read: {exc.strerror}") from None
        tasks: list[Task] = []
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                data = json.loads(line)
            except json.JSONDecodeError as exc:
                raise UsageError(f"{self.manifest}:{number}: not JSON: {exc.msg}") from None
            if not isinstance(data, dict) or data.get("index") != len(tasks):
                raise UsageError(f"{self.manifest}:{number}: expected the task with index "
                                 f"{len(tasks)}")
            try:
                task = Task.from_dict({k: v for k, v in data.items() if k != "index"})
            except UsageError as exc:
                raise UsageError(f"{self.manifest}:{number}: {exc}") from None
            for key, value in (("id", task.id), ("suite", task.suite)):  # both name files: records/<id>.json
                if not _plain_name(str(value)):
                    raise UsageError(f"{self.manifest}:{number}: task {key} {value!r} is not a plain file name "
                                     "(no '/', no leading '.'): pomsat writes nothing outside the run folder")
            tasks.append(task)
        return tasks

    # -- submissions ---------------------------------------------------------------------------
    def read_jobs(self) -> list[dict[str, Any]]:
        if not self.jobs_file.exists():
            return []
        try:
            data = json.loads(self.jobs_file.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise UsageError(f"{self.jobs_file}: unreadable ({exc})") from None
        if not isinstance(data, list):
            raise UsageError(f"{self.jobs_file}: expected a list of submissions")
        return data

    def append_job(self, entry: dict[str, Any]) -> None:
        """Add one submission to ``jobs.json``; earlier submissions are kept."""
        jobs = self.read_jobs()
        jobs.append(entry)
        text = "[\n" + ",\n".join(json.dumps(job, sort_keys=True) for job in jobs) + "\n]\n"
        write_atomic(self.jobs_file, text, force=True)

    def read_options(self) -> dict[str, Any]:
        """The options of ``pomsat array`` that created the folder ({} if not recorded)."""
        try:
            data = json.loads(self.options_file.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return {}
        except (OSError, json.JSONDecodeError) as exc:
            raise UsageError(f"{self.options_file}: unreadable ({exc})") from None
        return data if isinstance(data, dict) else {}

    def write_options(self, options: dict[str, Any]) -> None:
        write_atomic(self.options_file, json.dumps(options, indent=1, sort_keys=True) + "\n",
                     force=True)

    def attempts(self) -> dict[int, tuple[str, int]]:
        """``{manifest index: (job id, array index)}`` of each task's latest submission."""
        latest: dict[int, tuple[str, int]] = {}
        for job in self.read_jobs():
            if "elements" in job:  # packed: element i runs the manifest lines elements[i]
                for element, indices in enumerate(job["elements"]):
                    for index in indices:
                        latest[int(index)] = (str(job["job_id"]), element)
                continue
            offset = int(job.get("offset", 0))
            for index in job.get("indices", []):
                latest[int(index)] = (str(job["job_id"]), int(index) - offset)
        return latest


def _plain_name(name: str) -> bool:
    """A name that is one file name inside a folder: no separator, no ``..``, no NUL, not empty.

    >>> _plain_name("m3__kissat__r1"), _plain_name("../../x"), _plain_name(".hidden"), _plain_name("")
    (True, False, False, False)
    """
    return bool(name) and not name.startswith(".") and "/" not in name and "\\" not in name and "\0" not in name
