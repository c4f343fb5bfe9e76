"""A throw-away one-node SLURM cluster on localhost, for tests.

Plain stdlib. Two entry points:

* ``ensure_slurm_installed()`` installs Debian's ``slurmctld slurmd
  slurm-client munge`` with apt if the daemons are missing and says how long
  that took (or why it could not).
* ``one_node_cluster(workdir, cpus=2, timeout_s=60)`` is a context manager
  that writes a ``slurm.conf`` into ``workdir``, starts ``munged``,
  ``slurmctld`` and ``slurmd`` in the foreground as children of this Python
  process (each in its own process group), waits until ``sinfo`` reports the
  node idle, yields a :class:`Cluster`, and on exit cancels all jobs and kills
  every process it started.  Nothing is written outside ``workdir`` except,
  when no other SLURM config claims it, the symlink ``/run/slurm/conf`` (see
  ``FINDINGS.md``: the jobstep plugin strips ``SLURM_CONF`` before its nested
  ``srun``, so the config must be findable at a default location); the link
  is removed again on exit.

Everything is bounded: every wait has a timeout and failures raise
:class:`ClusterError` carrying the tail of the daemon logs.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import os
import re
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import Iterator, NamedTuple

APT_PACKAGES = ("slurmctld", "slurmd", "slurm-client", "munge")
DAEMONS = ("slurmctld", "slurmd", "munged")
CLIENTS = ("sbatch", "srun", "squeue", "sinfo", "scontrol", "scancel")
SBIN = ("/usr/sbin", "/sbin")
RUN_CONF_LINK = Path("/run/slurm/conf")


class ClusterError(RuntimeError):
    """The cluster could not be started (message carries the log tails)."""


class InstallResult(NamedTuple):
    ok: bool
    reason: str
    seconds: float  # wall time spent in apt (0.0 if nothing was installed)
    installed_now: bool

    def __bool__(self) -> bool:  # ``if ensure_slurm_installed(): ...``
        return self.ok


def _which(name: str) -> str | None:
    path = os.environ.get("PATH", "") + os.pathsep + os.pathsep.join(SBIN)
    return shutil.which(name, path=path)


def missing_tools() -> list[str]:
    return [t for t in DAEMONS + CLIENTS if _which(t) is None]


def ensure_slurm_installed(timeout_s: float = 900) -> InstallResult:
    """Install SLURM + munge from Debian if any daemon/client is missing.

    Returns ``InstallResult(ok, reason, seconds, installed_now)``; ``ok`` is
    False (with a reason) when the tools are missing and cannot be installed:
    not root, no ``apt-get``, or apt failing.
    """
    missing = missing_tools()
    if not missing:
        return InstallResult(True, "already installed", 0.0, False)
    if os.geteuid() != 0:
        return InstallResult(
            False, f"missing {missing} and not root, cannot apt-get install", 0.0, False
        )
    apt = shutil.which("apt-get")
    if apt is None:
        return InstallResult(False, f"missing {missing} and no apt-get", 0.0, False)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    t0 = time.monotonic()
    steps = (
        [apt, "update", "-q"],
        [apt, "install", "-y", "-q", "--no-install-recommends", *APT_PACKAGES],
    )
    for cmd in steps:
        left = timeout_s - (time.monotonic() - t0)
        try:
            p = subprocess.run(
                cmd, env=env, capture_output=True, text=True, timeout=max(left, 1)
            )
        except subprocess.TimeoutExpired:
            return InstallResult(
                False, f"{' '.join(cmd)} timed out after {timeout_s}s", 0.0, False
            )
        if p.returncode != 0:
            tail = (p.stdout + p.stderr)[-2000:]
            return InstallResult(
                False, f"{' '.join(cmd)} failed ({p.returncode}):\n{tail}", 0.0, False
            )
    seconds = time.monotonic() - t0
    still = missing_tools()
    if still:
        return InstallResult(False, f"apt ran but {still} still missing", seconds, True)
    return InstallResult(True, f"installed {' '.join(APT_PACKAGES)}", seconds, True)


def slurm_version() -> str:
    # not `sinfo --version`: every client, even for --version, first needs a
    # slurm.conf ("fatal: Could not establish a configuration source")
    p = subprocess.run(
        [_which("slurmctld") or "slurmctld", "-V"], capture_output=True, text=True
    )
    return p.stdout.strip()


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _node_hardware() -> tuple[str, int]:
    """(short hostname, RealMemory MiB) as ``slurmd -C`` reports them."""
    host = socket.gethostname().split(".")[0]
    mem = None
    p = subprocess.run(
        [_which("slurmd") or "slurmd", "-C"], capture_output=True, text=True, timeout=30
    )
    for tok in p.stdout.split():
        if tok.startswith("RealMemory="):
            mem = int(tok.split("=", 1)[1])
        elif tok.startswith("NodeName="):
            host = tok.split("=", 1)[1]
    if mem is None:  # fall back to /proc/meminfo
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                mem = int(line.split()[1]) // 1024
    return host, int(mem)


def _resolves_to_loopback(host: str) -> bool:
    try:
        return socket.gethostbyname(host).startswith("127.")
    except OSError:
        return False


SLURM_CONF_TEMPLATE = """\
# Written by tests/slurm/cluster.py: a one-node test cluster.
ClusterName={cluster}
SlurmctldHost={host}({addr})
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={munge_socket}
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/log/slurmctld.log
SlurmdLogFile={d}/log/slurmd.log
MailProg=/bin/true
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
MinJobAge=300
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
MaxJobCount=10000
NodeName={host} NodeAddr={addr} CPUs={cpus} RealMemory={mem} State=UNKNOWN
PartitionName={partition} Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


@dataclasses.dataclass
class Cluster:
    workdir: Path
    conf: Path
    node: str
    partition: str
    cluster_name: str
    env: dict  # os.environ + SLURM_CONF: use for every SLURM client call
    startup_seconds: float = 0.0
    hostname_resolves: bool = True
    procs: dict = dataclasses.field(default_factory=dict)

    def run(self, *cmd: str, timeout: float = 60, check: bool = True):
        return subprocess.run(
            list(cmd), env=self.env, capture_output=True, text=True,
            timeout=timeout, check=check,
        )

    def log_tail(self, n: int = 40) -> str:
        out = []
        for f in sorted((self.workdir / "log").glob("*")):
            lines = f.read_text(errors="replace").splitlines()[-n:]
            out.append(f"==> {f} <==\n" + "\n".join(lines))
        return "\n".join(out)


def _wait(pred, timeout_s: float, what: str, cluster: Cluster, interval=0.25):
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        for name, p in cluster.procs.items():
            if p.poll() is not None:
                raise ClusterError(
                    f"{name} exited with {p.returncode} while waiting for {what}\n"
                    + cluster.log_tail()
                )
        try:
            last = pred()
            if last is True:
                return
        except Exception as e:  # noqa: BLE001 - keep polling until deadline
            last = e
        time.sleep(interval)
    raise ClusterError(
        f"timed out after {timeout_s}s waiting for {what} (last: {last!r})\n"
        + cluster.log_tail()
    )


PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def _start(cluster: Cluster, name: str, cmd: list[str]) -> None:
    # Own process group (so we can killpg it), and SIGTERM if the Python
    # process dies without running our `finally` (e.g. SIGKILLed pytest).
    log = open(cluster.workdir / "log" / f"{name}.stdout", "wb")
    cluster.procs[name] = subprocess.Popen(
        cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        env=cluster.env, start_new_session=True, cwd=cluster.workdir,
        preexec_fn=_die_with_parent,
    )
    log.close()


def _descendants(root_pids: set[int]) -> set[int]:
    """All live processes whose parent chain reaches one of ``root_pids``."""
    parent = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                for line in (d / "status").read_text().splitlines():
                    if line.startswith("PPid:"):
                        parent[int(d.name)] = int(line.split()[1])
                        break
            except OSError:
                pass
    found = set()
    for pid in parent:
        p, seen = pid, set()
        while p in parent and p not in seen:
            seen.add(p)
            if p in root_pids:
                found.add(pid)
                break
            p = parent[p]
    return found


def _stepd_pids(workdir: Path) -> set[int]:
    """slurmstepd processes belonging to this cluster.

    slurmstepd double-forks away from slurmd (its parent becomes init), so
    find it by name *and* by holding files under our spool dir / our conf.
    """
    pids = set()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if not (d / "cmdline").read_bytes().startswith(b"slurmstepd"):
                continue
            environ = (d / "environ").read_bytes()
        except OSError:
            continue
        if str(workdir).encode() in environ:
            pids.add(int(d.name))
            continue
        try:
            for fd in (d / "fd").iterdir():
                if str(workdir) in os.readlink(fd):
                    pids.add(int(d.name))
                    break
        except OSError:
            pass
    return pids


PR_SET_CHILD_SUBREAPER, PR_GET_CHILD_SUBREAPER = 36, 37


def _set_subreaper(on: bool) -> bool | None:
    """Make this process the reaper of orphaned descendants (Linux prctl).

    slurmstepd double-forks, so its parent becomes PID 1; here PID 1 reaps
    late, leaving ``[slurmstepd] <defunct>`` entries in ``pgrep``.  As a
    subreaper we get those orphans and reap them ourselves.  Returns the
    previous setting (None if prctl is unavailable).
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        old = ctypes.c_int(0)
        libc.prctl(PR_GET_CHILD_SUBREAPER, ctypes.byref(old), 0, 0, 0)
        libc.prctl(PR_SET_CHILD_SUBREAPER, int(on), 0, 0, 0)
        return bool(old.value)
    except (OSError, AttributeError):
        return None


def _proc_status(pid: int) -> dict:
    out = {}
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            k, _, v = line.partition(":")
            out[k] = v.strip()
    return out


def _reap_orphans(pids: set[int], deadline: float) -> None:
    """waitpid() our slurmstepd orphans (and ``pids``) until gone or deadline."""
    me = os.getpid()
    while True:
        pending = []
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            pid = int(d.name)
            st = _proc_status(pid)
            if st.get("PPid") != str(me):
                continue
            if st.get("Name", "").startswith("slurmstepd") or pid in pids:
                pending.append(pid)
        for pid in pending:
            with contextlib.suppress(ChildProcessError, OSError):
                os.waitpid(pid, os.WNOHANG)
        alive = [p for p in pending if Path(f"/proc/{p}").exists()]
        if not alive or time.monotonic() > deadline:
            return
        time.sleep(0.1)


def _kill_pids(pids: set[int], sig: int) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, sig)


def _stop(cluster: Cluster) -> None:
    # 1. cancel jobs while the daemons are still up (kills job steps cleanly)
    if cluster.procs.get("slurmctld") and cluster.procs["slurmctld"].poll() is None:
        with contextlib.suppress(Exception):
            cluster.run("scancel", "--quiet", "--full", "--partition",
                        cluster.partition, timeout=15, check=False)
            deadline = time.monotonic() + 15
            while time.monotonic() < deadline:
                q = cluster.run("squeue", "-h", "-o", "%i", timeout=10, check=False)
                if q.returncode != 0 or not q.stdout.strip():
                    break
                time.sleep(0.5)
    # 2. kill the daemons' process groups (slurmd first), and their offspring
    roots = {p.pid for p in cluster.procs.values()}
    extra = _descendants(roots) | _stepd_pids(cluster.workdir)
    for name in ("slurmd", "slurmctld", "munged"):
        p = cluster.procs.get(name)
        if p is not None and p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGTERM)
    _kill_pids(extra, signal.SIGTERM)
    deadline = time.monotonic() + 10
    for p in cluster.procs.values():
        with contextlib.suppress(subprocess.TimeoutExpired):
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
    leftovers = (_descendants(roots) | _stepd_pids(cluster.workdir) | extra)
    for p in cluster.procs.values():
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)
    _kill_pids({pid for pid in leftovers if Path(f"/proc/{pid}").exists()},
               signal.SIGKILL)
    for p in cluster.procs.values():  # anything left in the daemons' groups
        with contextlib.suppress(Exception):
            os.killpg(p.pid, signal.SIGKILL)
    _reap_orphans(extra | leftovers, time.monotonic() + 10)


@contextlib.contextmanager
def one_node_cluster(
    workdir: os.PathLike | str, cpus: int = 2, timeout_s: float = 60,
    link_run_conf: bool = True,
) -> Iterator[Cluster]:
    """Start munged + slurmctld + slurmd for one node on localhost.

    ``workdir`` must be an empty or non-existing directory (it is used for
    config, state, spool, munge key/socket and logs, and removed on exit).
    """
    t0 = time.monotonic()
    if os.geteuid() != 0:
        raise ClusterError("one_node_cluster needs root (SlurmUser=root)")
    missing = missing_tools()
    if missing:
        raise ClusterError(f"SLURM tools missing: {missing}")
    d = Path(workdir).resolve()
    d.mkdir(parents=True, exist_ok=True)
    d.chmod(0o700)  # munged refuses group/world-writable socket dirs
    for sub in ("state", "spool", "log", "munge"):
        (d / sub).mkdir(exist_ok=True)
    (d / "munge").chmod(0o700)

    host, mem = _node_hardware()
    addr = "127.0.0.1"
    cluster_name = f"t{os.getpid()}"  # short, lower-case: used in state files
    partition = "debug"
    munge_socket = d / "munge" / "munge.socket.2"
    conf = d / "slurm.conf"
    conf.write_text(SLURM_CONF_TEMPLATE.format(
        cluster=cluster_name, host=host, addr=addr, ctld_port=_free_port(),
        slurmd_port=_free_port(), munge_socket=munge_socket, d=d, cpus=cpus,
        mem=mem, partition=partition,
    ))
    # cgroup.conf is not needed (no cgroup plugins); plugstack is Debian's.
    env = dict(os.environ, SLURM_CONF=str(conf))
    for k in list(env):  # don't inherit an outer allocation's settings
        if k.startswith(("SLURM_JOB", "SLURM_STEP", "SBATCH_", "SRUN_", "SALLOC_")):
            env.pop(k)
    cluster = Cluster(d, conf, host, partition, cluster_name, env)
    # SLURM itself is told the address (NodeAddr, SlurmctldHost=host(addr));
    # MPICH's hydra, though, connects back to `hostname`, so record this.
    cluster.hostname_resolves = _resolves_to_loopback(host)

    linked = False
    old_subreaper = _set_subreaper(True)
    try:
        key = d / "munge" / "munge.key"
        subprocess.run([_which("mungekey"), "--create", "--keyfile", str(key),
                        "--force"], check=True, capture_output=True, timeout=30)
        key.chmod(0o400)
        _start(cluster, "munged", [
            _which("munged"), "--foreground", "--force",
            f"--socket={munge_socket}", f"--key-file={key}",
            f"--pid-file={d / 'munge' / 'munged.pid'}",
            f"--seed-file={d / 'munge' / 'munged.seed'}",
            f"--log-file={d / 'log' / 'munged.log'}",
        ])
        _wait(munge_socket.exists, timeout_s, "munge socket", cluster)

        _start(cluster, "slurmctld", [_which("slurmctld"), "-D", "-c", "-i",
                                      "-f", str(conf)])
        _wait(lambda: cluster.run("scontrol", "ping", timeout=10, check=False)
              .stdout.count("UP") >= 1 or None, timeout_s, "slurmctld UP", cluster)

        if link_run_conf:
            linked = _link_run_conf(d)
        _start(cluster, "slurmd", [_which("slurmd"), "-D", "-f", str(conf),
                                   "-N", host])

        def node_idle():
            s = cluster.run("sinfo", "-h", "-N", "-o", "%N %t", timeout=10,
                            check=False).stdout.split()
            return (len(s) >= 2 and s[1] == "idle") or " ".join(s)

        _wait(node_idle, timeout_s, f"node {host} idle in sinfo", cluster)
        cluster.startup_seconds = time.monotonic() - t0
        yield cluster
    finally:
        try:
            _stop(cluster)
        finally:
            if linked:
                _unlink_run_conf(d)
            if old_subreaper is not None:
                _set_subreaper(old_subreaper)
            shutil.rmtree(d, ignore_errors=True)


def _link_run_conf(d: Path) -> bool:
    """Point /run/slurm/conf at ``d`` if no SLURM config exists elsewhere.

    libslurm 22.05 looks for its config in $SLURM_CONF, then
    /etc/slurm/slurm.conf, then /run/slurm/conf/slurm.conf (the configless
    cache link).  Returns True if we created the link (and must remove it).
    """
    if RUN_CONF_LINK.is_symlink() and _is_stale_test_link(RUN_CONF_LINK):
        # Left by a test cluster that was killed before its clean-up ran: its
        # controller is gone, and nested `srun`s would try to reach it.
        RUN_CONF_LINK.unlink()
    if Path("/etc/slurm/slurm.conf").exists() or RUN_CONF_LINK.exists() \
            or RUN_CONF_LINK.is_symlink():
        return False
    RUN_CONF_LINK.parent.mkdir(parents=True, exist_ok=True)
    RUN_CONF_LINK.symlink_to(d)
    return True


def _is_stale_test_link(link: Path) -> bool:
    """True if ``link`` points at a config written by this module whose
    slurmctld no longer listens (or at nothing at all)."""
    conf = link / "slurm.conf"
    if not conf.exists():
        return True
    text = conf.read_text(errors="replace")
    if not text.startswith(SLURM_CONF_TEMPLATE.splitlines()[0]):
        return False  # someone else's configuration: leave it alone
    port = re.search(r"^SlurmctldPort=(\d+)", text, re.M)
    if port is None:
        return True
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(2)
        return s.connect_ex(("127.0.0.1", int(port.group(1)))) != 0


def _unlink_run_conf(d: Path) -> None:
    with contextlib.suppress(OSError):
        if RUN_CONF_LINK.is_symlink() and os.readlink(RUN_CONF_LINK) == str(d):
            RUN_CONF_LINK.unlink()
    with contextlib.suppress(OSError):
        RUN_CONF_LINK.parent.rmdir()  # only if empty
