"""A real single-node SLURM for tests: munged, slurmctld and slurmd on this
machine, from Debian's slurm-wlm and munge, with a configuration of its
own in a temporary folder (free ports, no accounting, process tracking by
/proc, no cgroups). Needs root (the daemons run as root). start() raises
ClusterError saying why when SLURM cannot start here; the test then fails
with that reason (it does not skip).
"""
import os
import shutil
import socket
import subprocess
import tempfile
import time

STARTUP_S = 60.0


class ClusterError(RuntimeError):
    pass


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def memory_mb():
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemTotal:"):
                return max(1024, int(line.split()[1]) // 1024 - 1024)
    return 1024


class SlurmCluster:
    def __init__(self):
        self.dir = None
        self.env = None
        self.started_munged = False
        self.node = socket.gethostname().split(".")[0]

    # -- the commands, with this cluster's configuration ----------------------
    def run(self, *args, check=True, timeout=60):
        proc = subprocess.run(list(args), env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=timeout)
        if check and proc.returncode != 0:
            raise ClusterError("%s failed (%d): %s" % (" ".join(args), proc.returncode,
                                                       proc.stderr.decode(errors="replace").strip()))
        return proc.stdout.decode()

    def wait_for(self, condition, what, timeout=STARTUP_S, interval=0.25):
        """Polls `condition` (the daemons have no event to wait on) until it
        is true; raises ClusterError naming `what` after `timeout`."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            time.sleep(interval)
        raise ClusterError("timed out waiting for %s; slurmctld log:\n%s\nslurmd log:\n%s" % (
            what, self.tail("slurmctld.log"), self.tail("slurmd.log")))

    def tail(self, name, lines=15):
        try:
            with open(os.path.join(self.dir, name), errors="replace") as f:
                return "".join(f.readlines()[-lines:])
        except OSError:
            return "(none)"

    # -- start and stop ---------------------------------------------------
    def start(self):
        if os.geteuid() != 0:
            raise ClusterError("the SLURM test cluster needs root (slurmd runs jobs as root here)")
        for tool in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol", "sinfo"):
            if not shutil.which(tool) and not os.path.exists("/usr/sbin/" + tool):
                raise ClusterError("%s is not installed (Debian packages slurm-wlm and munge)" % tool)
        self.dir = tempfile.mkdtemp(prefix="opac_slurm_")
        os.chmod(self.dir, 0o755)
        for sub in ("state", "spool"):
            os.makedirs(os.path.join(self.dir, sub))
        conf = os.path.join(self.dir, "slurm.conf")
        with open(conf, "w") as f:
            f.write(self.config())
        self.env = dict(os.environ, SLURM_CONF=conf)
        self.start_munged()
        subprocess.run(["/usr/sbin/slurmctld", "-f", conf], env=self.env, check=True)
        subprocess.run(["/usr/sbin/slurmd", "-f", conf], env=self.env, check=True)
        self.wait_for(self.node_idle, "the node to come up idle")
        return self

    def config(self):
        d = self.dir
        return "\n".join([
            "ClusterName=opactest",
            "SlurmctldHost=%s(127.0.0.1)" % self.node,
            "SlurmUser=root", "SlurmdUser=root",
            "SlurmctldPort=%d" % free_port(), "SlurmdPort=%d" % free_port(),
            "AuthType=auth/munge",
            "StateSaveLocation=%s/state" % d, "SlurmdSpoolDir=%s/spool" % d,
            "SlurmctldPidFile=%s/slurmctld.pid" % d, "SlurmdPidFile=%s/slurmd.pid" % d,
            "SlurmctldLogFile=%s/slurmctld.log" % d, "SlurmdLogFile=%s/slurmd.log" % d,
            "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
            "SelectType=select/cons_tres", "SelectTypeParameters=CR_CPU",
            "SchedulerType=sched/backfill",
            "AccountingStorageType=accounting_storage/none", "JobAcctGatherType=jobacct_gather/none",
            "JobCompType=jobcomp/none", "MpiDefault=none", "ReturnToService=2",
            "KillWait=60",
            "NodeName=%s NodeAddr=127.0.0.1 CPUs=%d RealMemory=%d State=UNKNOWN" % (
                self.node, os.cpu_count() or 1, memory_mb()),
            "PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP", ""])

    def start_munged(self):
        if subprocess.run(["pgrep", "-x", "munged"], stdout=subprocess.DEVNULL).returncode == 0:
            return
        if not os.path.exists("/etc/munge/munge.key"):
            raise ClusterError("/etc/munge/munge.key is missing (reinstall the munge package)")
        os.makedirs("/run/munge", exist_ok=True)
        shutil.chown("/run/munge", "munge", "munge")
        subprocess.run(["runuser", "-u", "munge", "--", "/usr/sbin/munged"], check=True)
        self.started_munged = True
        self.wait_for(lambda: os.path.exists("/run/munge/munge.socket.2"), "munged's socket")

    def node_idle(self):
        out = subprocess.run(["sinfo", "-h", "-N", "-o", "%T"], env=self.env, stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL).stdout.decode().split()
        return out == ["idle"]

    def stop(self):
        if self.dir is None:
            return
        for name in ("slurmd.pid", "slurmctld.pid"):
            try:
                with open(os.path.join(self.dir, name)) as f:
                    pid = int(f.read().strip())
                os.kill(pid, 15)
                deadline = time.monotonic() + 30
                while time.monotonic() < deadline and os.path.exists("/proc/%d" % pid):
                    time.sleep(0.1)
            except (OSError, ValueError):
                pass
        if self.started_munged:
            subprocess.run(["pkill", "-x", "munged"])
        shutil.rmtree(self.dir, ignore_errors=True)
        self.dir = None

    # -- jobs ---------------------------------------------------------------
    def task_state(self, job, index):
        """The SLURM state of one array task, or None once SLURM has no such
        pending or running task."""
        out = self.run("squeue", "-h", "-r", "-j", str(job), "-o", "%K %T", check=False).split("\n")
        for line in out:
            parts = line.split()
            if len(parts) == 2 and parts[0] == str(index):
                return parts[1]
        return None

    def job_gone(self, job):
        """True once SLURM has no pending or running task of `job`. A query
        that fails for another reason (slurmctld busy scheduling, a socket
        timeout) says nothing: it is not taken for the job's end."""
        proc = subprocess.run(["squeue", "-h", "-r", "-j", str(job), "-o", "%i"], env=self.env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
        if proc.returncode == 0:
            return proc.stdout.decode().strip() == ""
        return "Invalid job id" in proc.stderr.decode(errors="replace")
