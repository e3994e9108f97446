"""A throw-away single-node SLURM for the tests (test support, not a test file).

The real-SLURM tests need ``sbatch`` to reach a controller that runs jobs on this machine. On CI and
on a fresh machine there is none, so :func:`slurm_cluster` builds one, as root, the way
docs/cluster.md describes: install Debian's packages if ``sbatch`` is missing, write a ``slurm.conf``
into a temporary folder (node ``localhost``, ``proctrack/linuxproc``, ``task/none``, every state,
spool, pid and log file in that folder), start munged, slurmctld and ``slurmd -N localhost`` in the
foreground as our own children, and wait until ``sinfo`` shows the node idle.

It never touches a SLURM that was already running: our daemons listen on free ports chosen now
and keep their state in the temporary folder, an already running munged is reused and left alone,
and teardown stops exactly the processes this module started, by pid (try/finally and atexit).

Everything that talks to SLURM must see ``SLURM_CONF``; while the cluster is up it is set in
``os.environ`` (so subprocesses such as ``pomsat array`` inherit it) and is available as
:attr:`SlurmCluster.env`.
"""

from __future__ import annotations

import atexit
import os
import secrets
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import pytest

PACKAGES = ("slurm-wlm", "slurmctld", "slurmd", "munge", "slurm-client")
MUNGE_KEY = Path("/etc/munge/munge.key")
MUNGE_RUN = Path("/run/munge")
IDLE_TIMEOUT_S = 60.0
#: small on purpose: a 20-task suite fits one array (indices 0-19), a larger one is split
TEST_MAX_ARRAY_SIZE = 20

_CONF_TEMPLATE = """\
ClusterName=pomsat
SlurmctldHost=localhost
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation={dir}/state
SlurmdSpoolDir={dir}/spool
SlurmctldPidFile={dir}/slurmctld.pid
SlurmdPidFile={dir}/slurmd.pid
SlurmctldLogFile={dir}/slurmctld.log
SlurmdLogFile={dir}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1,bf_interval=1
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/linux
AccountingStorageType=accounting_storage/none
MinJobAge=300
MaxArraySize={max_array_size}
NodeName=localhost NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""


class ClusterUnavailable(RuntimeError):
    """SLURM could not be installed or started here (the caller decides whether to skip)."""


@dataclass
class SlurmCluster:
    """A running single-node cluster: its folder, its configuration and the daemons we started."""

    folder: Path
    conf: Path
    env: dict[str, str]
    procs: list[tuple[str, subprocess.Popen]] = field(default_factory=list)

    def run(self, *argv: str, check: bool = True, timeout: float = 30) -> subprocess.CompletedProcess:
        """Run a SLURM client command against this cluster and return its completed process."""
        return subprocess.run(list(argv), env=self.env, capture_output=True, text=True,
                              check=check, timeout=timeout)

    def logs(self) -> str:
        """The daemons' log files, for a failure message."""
        parts = []
        for log in sorted(self.folder.glob("*.log")):
            text = log.read_text(errors="replace")
            parts.append(f"==== {log.name} (last 4000 chars)\n{text[-4000:]}")
        return "\n".join(parts) or "(no daemon logs)"

    def stop(self) -> None:
        """Stop the daemons this cluster started (reverse order), by pid; idempotent."""
        while self.procs:
            name, proc = self.procs.pop()
            _stop(proc)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=10)


def _is_root() -> bool:
    return os.geteuid() == 0


def ensure_installed() -> None:
    """Install the Debian SLURM packages when ``sbatch`` is missing (root only)."""
    if shutil.which("sbatch") and shutil.which("slurmctld") and shutil.which("slurmd") \
            and shutil.which("munged"):
        return
    if not _is_root():
        raise ClusterUnavailable("sbatch is missing and we are not root: cannot install SLURM")
    if not shutil.which("apt-get"):
        raise ClusterUnavailable("sbatch is missing and there is no apt-get to install it")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for argv in (["apt-get", "update"],
                 ["apt-get", "install", "-y", "--no-install-recommends", *PACKAGES]):
        done = subprocess.run(argv, env=env, capture_output=True, text=True)
        if done.returncode != 0:
            raise ClusterUnavailable(f"{' '.join(argv)} failed ({done.returncode}):\n"
                                     f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    for tool in ("sbatch", "slurmctld", "slurmd", "munged"):
        if not shutil.which(tool, path=os.environ.get("PATH", "") + ":/usr/sbin:/sbin"):
            raise ClusterUnavailable(f"{tool} still missing after installing {PACKAGES}")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _cpus() -> int:
    """2 CPUs as in docs/cluster.md, fewer on a smaller machine (more would drain the node)."""
    return max(1, min(2, os.cpu_count() or 1))


def _memory_mb() -> int:
    """Most of the machine's memory: jobs' ``--mem`` must fit, more than real would drain."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // (1024 * 1024)
    return max(1, int(total * 0.9))


def _munge_works(env: dict[str, str]) -> bool:
    munge = shutil.which("munge")
    unmunge = shutil.which("unmunge")
    if not (munge and unmunge):
        return False
    try:
        cred = subprocess.run([munge, "-n"], env=env, capture_output=True, timeout=5)
        if cred.returncode != 0:
            return False
        back = subprocess.run([unmunge], input=cred.stdout, env=env, capture_output=True,
                              timeout=5)
    except subprocess.TimeoutExpired:
        return False
    return back.returncode == 0


def _ensure_munge_key() -> None:
    if MUNGE_KEY.exists():
        return
    MUNGE_KEY.parent.mkdir(parents=True, exist_ok=True)
    MUNGE_KEY.write_bytes(secrets.token_bytes(1024))
    shutil.chown(MUNGE_KEY, "munge", "munge")
    MUNGE_KEY.chmod(0o400)


def _sbin(name: str) -> str:
    found = shutil.which(name) or shutil.which(name, path="/usr/sbin:/sbin")
    if not found:
        raise ClusterUnavailable(f"{name} not found")
    return found


def _start(cluster: SlurmCluster, name: str, argv: list[str], **kwargs: object) -> None:
    out = open(cluster.folder / f"{name}.stdout.log", "wb")
    try:
        proc = subprocess.Popen(argv, env=cluster.env, stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True, **kwargs)
    finally:
        out.close()
    cluster.procs.append((name, proc))


def _start_munged(cluster: SlurmCluster) -> None:
    if _munge_works(cluster.env):
        return  # someone else's munged: reuse it, never stop it
    _ensure_munge_key()
    MUNGE_RUN.mkdir(parents=True, exist_ok=True)
    shutil.chown(MUNGE_RUN, "munge", "munge")
    MUNGE_RUN.chmod(0o755)
    _start(cluster, "munged", [_sbin("munged"), "--foreground"], user="munge", group="munge",
           extra_groups=[])
    deadline = time.monotonic() + 15
    while not _munge_works(cluster.env):
        name, proc = cluster.procs[-1]
        if proc.poll() is not None or time.monotonic() > deadline:
            raise ClusterUnavailable(f"munged did not come up:\n{cluster.logs()}")
        time.sleep(0.2)


def _wait_idle(cluster: SlurmCluster) -> None:
    deadline = time.monotonic() + IDLE_TIMEOUT_S
    last = ""
    while time.monotonic() < deadline:
        for name, proc in cluster.procs:
            if proc.poll() is not None:
                raise ClusterUnavailable(f"{name} exited with {proc.returncode}:\n{cluster.logs()}")
        done = cluster.run("sinfo", "-h", "-N", "-o", "%N %t", check=False, timeout=10)
        last = (done.stdout + done.stderr).strip()
        if done.returncode == 0 and any(line.split()[1:2] == ["idle"]
                                        for line in done.stdout.splitlines()):
            return
        time.sleep(0.5)
    raise ClusterUnavailable(f"node not idle after {IDLE_TIMEOUT_S:.0f} s (sinfo: {last!r}):\n"
                             f"{cluster.logs()}")


@contextmanager
def slurm_cluster(folder: Path | None = None,
                  max_array_size: int = TEST_MAX_ARRAY_SIZE) -> Iterator[SlurmCluster]:
    """Install (if needed) and start a private single-node SLURM; stop it on exit.

    ``max_array_size`` becomes the cluster's ``MaxArraySize`` (array indices stay below it).
    Raises :class:`ClusterUnavailable` when that is impossible (not root, no apt-get, a daemon
    failed: the message carries the daemons' logs).
    """
    ensure_installed()
    if not _is_root():
        raise ClusterUnavailable("starting slurmd/slurmctld needs root")
    owned_folder = folder is None
    base = Path(tempfile.mkdtemp(prefix="pomsat-slurm-")) if folder is None else folder
    base.mkdir(parents=True, exist_ok=True)
    for sub in ("state", "spool"):
        (base / sub).mkdir(exist_ok=True)
    conf = base / "slurm.conf"
    conf.write_text(_CONF_TEMPLATE.format(dir=base, ctld_port=_free_port(),
                                          slurmd_port=_free_port(), cpus=_cpus(),
                                          memory_mb=_memory_mb(),
                                          max_array_size=max_array_size))
    path = os.environ.get("PATH", "")
    env = dict(os.environ, SLURM_CONF=str(conf), PATH=f"{path}:/usr/sbin:/sbin")
    cluster = SlurmCluster(folder=base, conf=conf, env=env)
    atexit.register(cluster.stop)
    previous = os.environ.get("SLURM_CONF")
    try:
        _start_munged(cluster)
        _start(cluster, "slurmctld", [_sbin("slurmctld"), "-D", "-c", "-f", str(conf)])
        _start(cluster, "slurmd", [_sbin("slurmd"), "-D", "-N", "localhost", "-f", str(conf)])
        _wait_idle(cluster)
        os.environ["SLURM_CONF"] = str(conf)
        yield cluster
    finally:
        if previous is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = previous
        cluster.stop()
        atexit.unregister(cluster.stop)
        if owned_folder:
            shutil.rmtree(base, ignore_errors=True)


@pytest.fixture(scope="session")
def slurm() -> Iterator[SlurmCluster]:
    """The session's private SLURM; skips only when it cannot be had and we are not root."""
    try:
        with slurm_cluster() as cluster:
            yield cluster
    except ClusterUnavailable as exc:
        if _is_root():
            pytest.fail(f"could not start a SLURM cluster as root: {exc}")
        pytest.skip(str(exc))
