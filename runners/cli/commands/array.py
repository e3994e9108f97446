"""``pomsat array``: a suite as SLURM job arrays, and resubmission of what did not finish.

``pomsat array SUITE [--out RUN_DIR]`` expands the suite into exactly the tasks of ``pomsat bench``,
writes the run folder (:mod:`pomsat.runners.experiments.rundir`) with one sbatch script per array (several when the
suite exceeds the cluster's MaxArraySize) and submits them. ``pomsat array RUN_DIR --resubmit``
submits only the tasks that have no record and are not queued or running.

Instances are not compiled up front: every element compiles its own instance, exactly as a local
task does, so the cluster runs the one code path :func:`pomsat.runners.experiments.tasks.run_task`.
"""

from __future__ import annotations

import argparse
import datetime as dt
import shutil
import sys
from pathlib import Path
from typing import Any, Sequence

from pomsat.compiler.errors import UsageError
from pomsat.runners.experiments import runstate
from pomsat.runners.experiments.slurm import render as slurm
from pomsat.runners.experiments.slurm import io as slurm_io
from pomsat.runners.experiments.records import write_atomic
from pomsat.runners.experiments.rundir import RunDir
from pomsat.runners.experiments.suite import Task, expand, load_suite, task_cores
from pomsat.runners.cli.outputs import output_folder
from pomsat.runners.cli.commands import COMMANDS

#: the states a resubmission runs again
RESUBMIT = ("failed", "missing")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "array", help=COMMANDS["array"],
        description="Write a run folder for SUITE (manifest, sbatch scripts, logs/, records/) and "
                    "submit it with sbatch; with --resubmit, RUN_DIR's tasks without a record.")
    p.add_argument("target", metavar="SUITE|RUN_DIR",
                   help="a suite file, or with --resubmit an existing run folder")
    p.add_argument("--out", metavar="RUN_DIR",
                   help="run folder to create (default: runs/<suite>-<date-time> here)")
    p.add_argument("--partition", metavar="P", help="sbatch --partition")
    p.add_argument("--account", metavar="A", help="sbatch --account")
    p.add_argument("--max-parallel", metavar="N", type=int,
                   help="at most N elements of an array run at once (--array=...%%N)")
    p.add_argument("--tasks-per-element", metavar="N", type=int, default=None,
                   help="run N tasks one after another in each array element (default 1); each "
                        "keeps its own limits and record, the element asks for their summed time")
    p.add_argument("--sbatch-arg", metavar="--NAME[=VALUE]", action="append", default=None,
                   dest="sbatch_args",
                   help="one more sbatch option for the scripts, written with '=' since it "
                        "starts with --: --sbatch-arg=--qos=long (repeatable; one long option each; "
                        "not those pomsat sets, such as --array, --time, --output)")
    p.add_argument("--resubmit", action="store_true",
                   help="RUN_DIR is a run folder: submit its failed and missing tasks "
                        "(not those with a record, queued or running)")
    p.add_argument("--dry-run", action="store_true", help="write the run folder, do not submit")
    p.set_defaults(func=run)


def check_options(args: argparse.Namespace) -> None:
    """Refuse bad submission options before anything is written (one line, exit 2)."""
    if args.max_parallel is not None and args.max_parallel < 1:
        raise UsageError(f"--max-parallel must be at least 1, not {args.max_parallel}")
    if args.tasks_per_element is not None and args.tasks_per_element < 1:
        raise UsageError(f"--tasks-per-element must be at least 1, not {args.tasks_per_element}")
    for option in ("partition", "account"):
        value = getattr(args, option)
        if value is not None:
            slurm.check_script_value(f"--{option}", value)
            if not value:
                raise UsageError(f"--{option} must not be empty")
    for text in args.sbatch_args or ():
        slurm.parse_sbatch_arg(text)
    if args.out is not None:
        slurm.check_run_dir(str(args.out), "--out")


def run(args: argparse.Namespace) -> int:
    check_options(args)
    if not args.dry_run and not slurm_io.have_sbatch():
        raise UsageError("sbatch not found: run on a SLURM login node, or use --dry-run")
    if args.resubmit:
        return _resubmit(args)
    target = Path(args.target)
    if target.is_dir():
        hint = " with --resubmit" if RunDir.at(target).is_run_dir() else ""
        raise UsageError(f"{target} is a folder; give a suite file (or a run folder{hint})")
    suite = load_suite(target)
    tasks = expand(suite)
    run_dir = RunDir.at(args.out or _default_out(suite.name))
    _create(run_dir)
    run_dir.write_manifest(tasks)
    shutil.copyfile(suite.path, run_dir.suite_copy)
    options = {"suite": suite.name, "partition": args.partition, "account": args.account,
               "max_parallel": args.max_parallel, "python": sys.executable,
               "tasks_per_element": args.tasks_per_element or 1,
               "sbatch_args": list(args.sbatch_args or ())}
    run_dir.write_options(options)
    submitted = _submit(run_dir, tasks, list(range(len(tasks))), options, args.dry_run)
    _say(run_dir, len(tasks), submitted, args.dry_run)
    return 0


def _default_out(suite_name: str) -> Path:
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{suite_name}-{stamp}"


def _create(run_dir: RunDir) -> None:
    if run_dir.is_run_dir():
        raise UsageError(f"{run_dir.path} is already a run folder: "
                         f"`pomsat array {run_dir.path} --resubmit` submits its missing tasks")
    if run_dir.path.exists() and (not run_dir.path.is_dir() or any(run_dir.path.iterdir())):
        raise UsageError(f"{run_dir.path} exists and is not an empty folder")
    slurm.check_run_dir(str(run_dir.path))
    for folder in (run_dir.path, run_dir.logs, run_dir.records):
        output_folder("--out", folder)


def _options(run_dir: RunDir, args: argparse.Namespace) -> dict[str, Any]:
    """The run's submission options, with the ones given on this command line overriding."""
    options = run_dir.read_options()
    for key in ("partition", "account", "max_parallel", "tasks_per_element", "sbatch_args"):
        if getattr(args, key) is not None:
            options[key] = getattr(args, key)
    options["python"] = sys.executable
    return options


def _resubmit(args: argparse.Namespace) -> int:
    if args.out:
        raise UsageError("--out makes no sense with --resubmit (the run folder is RUN_DIR)")
    run_dir = RunDir.at(args.target)
    tasks = run_dir.read_manifest()
    queue = slurm_io.queue_states()
    if queue is None:
        print("pomsat: squeue unavailable: assuming no task of this run is queued",
              file=sys.stderr)
    states = runstate.classify(run_dir, tasks, queue)
    todo = [s.index for s in states if s.state in RESUBMIT]
    tally = runstate.counts(states)
    print(f"{run_dir.path}: {len(tasks)} tasks: {tally['done']} done, "
          f"{tally['running'] + tally['pending']} queued or running, {len(todo)} to resubmit "
          f"({tally['failed']} failed, {tally['missing']} missing)")
    if not todo:
        return 0
    submitted = _submit(run_dir, tasks, todo, _options(run_dir, args), args.dry_run)
    _say(run_dir, len(todo), submitted, args.dry_run)
    return 0


def _element_limits(task: Task) -> dict[str, Any]:
    """A task's limits as its array element needs them: a racing task (``jobs: 2``) has two
    solver runs at once, each under the per-run memory limit."""
    limits = task.limits.as_dict()
    if limits.get("mem_mb") is not None:
        limits["mem_mb"] = float(limits["mem_mb"]) * task_cores(task.config)
    return limits


def _submit(run_dir: RunDir, tasks: Sequence[Task], indices: Sequence[int],
            options: dict[str, Any], dry_run: bool) -> list[tuple[Path, str | None]]:
    """Render (and unless ``dry_run`` submit) the arrays for these manifest indices.

    Returns each script with its job id (None in a dry run).
    """
    per_element = int(options.get("tasks_per_element") or 1)
    if per_element > 1:
        parts = slurm.pack_indices(indices, per_element, slurm_io.max_array_size())
    else:
        parts = slurm.split_indices(indices, slurm_io.max_array_size())
    first = run_dir.next_script_number()
    job_name = slurm.sanitize_job_name(f"pomsat-{options.get('suite') or tasks[0].suite}")
    submitted: list[tuple[Path, str | None]] = []
    for number, part in enumerate(parts, start=first):
        groups = part.elements or tuple((i,) for i in part.manifest_indices)
        time_s, mem_mb = slurm.packed_limits([_element_limits(tasks[i]) for i in group] for group in groups)
        ctx = slurm.SbatchContext(
            run_dir=str(run_dir.path), python=str(options["python"]), job_name=job_name,
            part=number, array=part, max_parallel=options.get("max_parallel"), time_s=time_s,
            mem_mb=mem_mb, partition=options.get("partition"), account=options.get("account"),
            cpus=max(task_cores(tasks[i].config) for group in groups for i in group),
            extra=tuple(options.get("sbatch_args") or ()))
        script = run_dir.script(number)
        write_atomic(script, slurm.render_sbatch(ctx), force=True)
        if dry_run:
            submitted.append((script, None))
            continue
        job_id = slurm_io.submit(script)
        submitted.append((script, job_id))
        entry: dict[str, Any] = {
            "job_id": job_id, "script": script.name, "offset": part.offset,
            "indices": list(part.manifest_indices), "array": ctx.array_spec,
            "submitted": dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        }
        if part.elements is not None:
            entry["elements"] = [list(element) for element in part.elements]
        run_dir.append_job(entry)
    return submitted


def _say(run_dir: RunDir, count: int, submitted: Sequence[tuple[Path, str | None]],
         dry_run: bool) -> None:
    scripts = " ".join(script.name for script, _ in submitted)
    if dry_run:
        print(f"{run_dir.path}: {count} tasks in {scripts} (dry run, nothing submitted)")
        print(f"submit them with: pomsat array {run_dir.path} --resubmit "
              "(records the job ids that collect needs)")
        return
    jobs = ", ".join(f"{job_id} ({script.name})" for script, job_id in submitted)
    print(f"{run_dir.path}: {count} tasks submitted as job {jobs}")
    print(f"follow with: pomsat collect {run_dir.path}")
