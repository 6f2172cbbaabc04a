"""A real single-node Slurm for tests: munged, slurmctld and slurmd in a temp folder.

Facts from reference/slurm.md: Debian slurm-wlm 22.05 + munge; no accounting database
(so anything that polls job state uses squeue); a fake GPU as gres "gpu" backed by
/dev/null. Everything lives under one temporary folder (config, state, logs, munge socket
and key, ports chosen free), client commands find it through SLURM_CONF, and every daemon
started here is stopped by its PID.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

DAEMONS = ("munged", "slurmctld", "slurmd")


def missing_programs() -> list[str]:
    need = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "srun", "scontrol"]
    return [p for p in need if shutil.which(p) is None]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _memory_mb() -> int:
    with open("/proc/meminfo") as fh:
        for line in fh:
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) // 1024
    return 2048


SLURM_CONF = """\
ClusterName=hydrosphtest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={munge_socket}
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
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
MpiDefault=none
SchedulerType=sched/builtin
InactiveLimit=0
KillWait=5
MinJobAge=30
GresTypes=gpu
NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem} Gres=gpu:1 State=UNKNOWN
PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


class SlurmCluster:
    def __init__(self, root: Path):
        self.dir = Path(root)
        self.procs: dict[str, subprocess.Popen] = {}
        self.conf = self.dir / "slurm.conf"
        self.env = dict(os.environ, SLURM_CONF=str(self.conf))

    def start(self, timeout: float = 60.0) -> None:
        d = self.dir
        for sub in ("state", "spool", "munge"):
            (d / sub).mkdir(parents=True, exist_ok=True)
        os.chmod(d / "munge", 0o700)
        key = d / "munge" / "munge.key"
        # A key of our own: the test does not touch the machine's munge set-up.
        key.write_bytes(os.urandom(128))
        os.chmod(key, 0o600)
        munge_socket = d / "munge" / "munge.socket"
        host = socket.gethostname().split(".")[0]
        cpus = os.cpu_count() or 1
        self.conf.write_text(
            SLURM_CONF.format(
                host=host,
                dir=d,
                ctld_port=_free_port(),
                d_port=_free_port(),
                munge_socket=munge_socket,
                cpus=cpus,
                mem=max(512, _memory_mb() // 2),
            )
        )
        (d / "gres.conf").write_text(f"NodeName={host} Name=gpu File=/dev/null\n")
        self._spawn(
            "munged",
            [
                "munged", "--foreground", "--force", f"--socket={munge_socket}",
                f"--key-file={key}", f"--pid-file={d / 'munge' / 'munged.pid'}",
                f"--log-file={d / 'munge' / 'munged.log'}",
                f"--seed-file={d / 'munge' / 'munged.seed'}",
            ],
        )  # fmt: skip
        self._wait(munge_socket.exists, 20, "munged socket")
        self._client_wrappers()
        self._spawn("slurmctld", ["slurmctld", "-D", "-i", "-f", str(self.conf)])
        self._spawn("slurmd", ["slurmd", "-D", "-f", str(self.conf)])
        self._wait(self._node_idle, timeout, "the node to be idle (sinfo)")

    def _client_wrappers(self) -> None:
        """Client commands that find this cluster's config from anywhere.

        The Snakemake jobstep plugin drops every SLURM_* variable (SLURM_CONF included)
        before its inner srun, so inside a job the client would look for
        /etc/slurm/slurm.conf. A real site has its config there (or runs configless); this
        test cluster keeps the machine's /etc alone and puts wrappers first on PATH.
        """
        bindir = self.dir / "bin"
        bindir.mkdir(exist_ok=True)
        for prog in ("srun", "sbatch", "squeue", "scancel", "sinfo", "scontrol"):
            real = shutil.which(prog)
            if real is None:
                continue
            w = bindir / prog
            w.write_text(f'#!/bin/sh\nSLURM_CONF="{self.conf}" exec "{real}" "$@"\n')
            w.chmod(0o755)
        self.env["PATH"] = f"{bindir}:{self.env.get('PATH', '')}"

    def _spawn(self, name: str, cmd: list[str]) -> None:
        log = open(self.dir / f"{name}.out", "w")  # noqa: SIM115
        self.procs[name] = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True
        )

    def _node_idle(self) -> bool:
        for name, proc in self.procs.items():
            if proc.poll() is not None:
                raise RuntimeError(f"{name} exited with {proc.returncode}: {self.logs()}")
        out = subprocess.run(
            ["sinfo", "-h", "-o", "%T"], env=self.env, capture_output=True, text=True, timeout=10
        )
        return out.returncode == 0 and out.stdout.strip() in ("idle", "mixed", "allocated")

    def _wait(self, pred, timeout, what) -> None:
        t0 = time.time()
        while time.time() - t0 < timeout:
            if pred():
                return
            time.sleep(0.5)
        raise RuntimeError(f"Slurm test cluster: timed out waiting for {what}\n{self.logs()}")

    def logs(self) -> str:
        parts = []
        for f in sorted(self.dir.glob("*.log")) + sorted(self.dir.glob("*.out")):
            with contextlib.suppress(OSError):
                parts.append(f"--- {f.name}\n" + f.read_text(errors="replace")[-3000:])
        return "\n".join(parts)

    def stop(self) -> None:
        """Stop every daemon started here, by PID: TERM, then KILL after 10 s."""
        for name in reversed(DAEMONS):
            proc = self.procs.get(name)
            if proc is None or proc.poll() is not None:
                continue
            with contextlib.suppress(ProcessLookupError):
                os.kill(proc.pid, signal.SIGTERM)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(proc.pid, signal.SIGKILL)
                proc.wait(10)

    def __enter__(self) -> SlurmCluster:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


@contextlib.contextmanager
def slurm_cluster(root: Path) -> Iterator[SlurmCluster]:
    with SlurmCluster(root) as cluster:
        yield cluster
