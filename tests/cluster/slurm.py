"""A single-node Slurm cluster inside a test's work folder: munged with a generated key, slurmctld and
slurmd in the foreground, a generated slurm.conf (2 CPUs, ports on 127.0.0.1, state and spool under
the folder), and the queries the test makes of it. Runs as root in a container: no systemd, no
cgroups (proctrack/linuxproc, task/none).
"""
import os
import re
import shutil
import socket
import tempfile

from sandbox import fail, tail, wait_for

DAEMONS = ("munged", "munge", "unmunge", "slurmctld", "slurmd")
CLIENTS = ("sbatch", "squeue", "scancel", "scontrol", "sinfo")
NODE = "node1"
FINAL_STATES = {"COMPLETED", "CANCELLED", "FAILED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL",
                "DEADLINE", "PREEMPTED"}


def require_tools():
    missing = [t for t in DAEMONS + CLIENTS if not which(t)]
    if missing:
        fail(f"Slurm or munge is not installed (missing {', '.join(missing)}): the Debian packages slurm-wlm, "
             f"slurmctld, slurmd and munge are in scripts/setup.sh's list; run `bash scripts/setup.sh build`")


def free_ports(n):
    socks = []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def which(tool):
    return shutil.which(tool, path=os.environ.get("PATH", "") + ":/usr/sbin:/sbin")


class Cluster:
    def __init__(self, sandbox, root):
        self.sb = sandbox
        self.root = root
        os.makedirs(root, exist_ok=True)
        # slurm.conf ends a value at white space: a folder whose path has some is named in it by a
        # link without any.
        self.conf_root = root
        if re.search(r"\s", root):
            link_dir = tempfile.mkdtemp(prefix="shadediff-slurm-")
            self.conf_root = os.path.join(link_dir, "root")
            os.symlink(root, self.conf_root)
            sandbox.on_stop(lambda: shutil.rmtree(link_dir, ignore_errors=True))
        self.munge_dir = os.path.join(self.conf_root, "munge")
        if len(self.munge_dir) > 90:  # a unix socket's path has at most 107 bytes
            self.munge_dir = tempfile.mkdtemp(prefix="shadediff-munge-")
            sandbox.on_stop(lambda: shutil.rmtree(self.munge_dir, ignore_errors=True))
        self.socket = os.path.join(self.munge_dir, "munge.socket")
        self.log_dir = os.path.join(root, "log")
        self.conf = os.path.join(root, "slurm.conf")
        for d in (root, self.munge_dir, self.log_dir, os.path.join(root, "state"), os.path.join(root, "spool")):
            os.makedirs(d, exist_ok=True)
        os.chmod(self.munge_dir, 0o711)  # munged wants its socket's folder searchable, not writable, by all
        for name in [n for n in self.sb.env if n.startswith(("SLURM_", "SBATCH_", "SQUEUE_", "SCONTROL_"))]:
            del self.sb.env[name]  # a Slurm the test itself runs under must not steer this one
        self.sb.env["SLURM_CONF"] = self.conf  # the client commands and the daemons read it
        self.jobs = []
        sandbox.on_stop(self.cancel_all, first=True)

    def logs(self):
        return "".join(f"\n  {name} (last lines):\n{tail(os.path.join(self.log_dir, name + '.log'))}"
                       for name in ("munged", "slurmctld", "slurmd"))

    def start(self):
        self._start_munge()
        ctld_port, d_port = free_ports(2)
        self._write_conf(ctld_port, d_port)
        self.sb.start("slurmctld", [which("slurmctld"), "-D", "-i", "-f", self.conf],
                      log=os.path.join(self.log_dir, "slurmctld.log"))
        self.sb.start("slurmd", [which("slurmd"), "-D", "-N", NODE, "-f", self.conf],
                      log=os.path.join(self.log_dir, "slurmd.log"))
        self.alive_or_fail()
        wait_for(f"node {NODE} to be idle (slurmctld on 127.0.0.1:{ctld_port}, slurmd on :{d_port})",
                 lambda: self.alive_or_fail() and self.node_state() == "idle", timeout=40, poll=0.2,
                 explain=lambda: f"; sinfo says '{self.node_state()}'{self.logs()}")

    def _start_munge(self):
        key_dir = os.path.join(self.munge_dir, "etc")
        os.makedirs(key_dir, mode=0o700, exist_ok=True)
        key = os.path.join(key_dir, "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        self.sb.start("munged", [which("munged"), "-F", "--force", f"--socket={self.socket}", f"--key-file={key}",
                                 f"--pid-file={self.munge_dir}/munged.pid", f"--seed-file={self.munge_dir}/munged.seed",
                                 f"--log-file={self.log_dir}/munged.file.log"],
                      log=os.path.join(self.log_dir, "munged.log"))

        wait_for("munged to encode and decode a credential", self._munge_ok, timeout=15, poll=0.1,
                 explain=self.logs)

    def _munge_ok(self):
        self.alive_or_fail()
        if not os.path.exists(self.socket):
            return False
        p = self.sb.run(["sh", "-c", f'"{which("munge")}" -S "$1" -n | "{which("unmunge")}" -S "$1"', "sh", self.socket],
                        check=False, what="munge -n | unmunge")
        return p.returncode == 0

    def _write_conf(self, ctld_port, d_port):
        r = self.conf_root
        text = f"""# generated by tests/cluster/slurm.py for one test run
ClusterName=shadediff-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={d_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={self.socket}
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
MailProg=/bin/true
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# finished jobs stay visible to scontrol for the whole test
MinJobAge=3600
# scancel: SIGTERM, then SIGKILL after this many seconds
KillWait=5
NodeName={NODE} NodeHostname=localhost NodeAddr=127.0.0.1 CPUs=2 Sockets=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes={NODE} Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.conf, "w") as f:
            f.write(text)

    def alive_or_fail(self):
        for name, p in self.sb.children:
            if name in ("munged", "slurmctld", "slurmd") and p.poll() is not None:
                how = f"was killed by signal {-p.returncode}" if p.returncode < 0 else f"exited with status {p.returncode}"
                fail(f"{name} {how}{self.logs()}")
        return True

    def node_state(self):
        p = self.sb.run([which("sinfo"), "-h", "-n", NODE, "-o", "%T"], check=False, timeout=15)
        return p.stdout.strip() if p.returncode == 0 else f"(sinfo failed: {p.stderr.strip()})"

    def cancel_all(self):
        """At the end: cancel what is still queued or running, so that slurmd ends the job steps
        (the sandbox kills whatever survives that)."""
        if not self.jobs or not all(p.poll() is None for _, p in self.sb.children):
            return
        self.sb.run([which("scancel")] + [str(j) for j in self.jobs], check=False, timeout=10)
        try:
            wait_for("the queue to empty", lambda: not self.sb.run([which("squeue"), "-h"], timeout=10).stdout.strip(),
                     timeout=15, poll=0.2)
        except Exception as e:
            print(f"cleanup: {e}")

    def submit_block(self, script, cwd):
        """Runs sbatch lines in one shell (as a user types them); the job ids of the lines
        `echo "array job $J"` and sbatch's "Submitted batch job N" that the script prints."""
        p = self.sb.run(["sh", "-c", script], cwd=cwd, what=script)
        ids = [int(i) for i in re.findall(r"^(?:array job|Submitted batch job) (\d+)$", p.stdout, re.M)]
        self.jobs += ids
        return ids

    def wait_job(self, job, timeout):
        """Waits until a plain (not array) job has ended; its scontrol fields. Fails at once when its
        dependency can never be satisfied (it would wait for ever)."""
        def fields():
            p = self.sb.run([which("scontrol"), "-o", "show", "job", str(job)], timeout=15)
            return dict(re.findall(r"(\w+)=(\S*)", p.stdout))

        def done():
            self.alive_or_fail()
            f = fields()
            if f.get("Reason") == "DependencyNeverSatisfied":
                fail(f"job {job}: its dependency {f.get('Dependency')} can never be satisfied")
            return f if f.get("JobState") in FINAL_STATES else None
        return wait_for(f"job {job} to end", done, timeout=timeout, poll=0.3,
                        explain=lambda: f"; state {fields().get('JobState')}{self.logs()}")

    def tasks(self, job):
        """{array task id: {field: value}} of an array job, from scontrol."""
        self.alive_or_fail()
        p = self.sb.run([which("scontrol"), "-o", "show", "job", str(job)], timeout=15)
        found = {}
        for line in p.stdout.splitlines():
            fields = dict(re.findall(r"(\w+)=(\S*)", line))
            if "ArrayTaskId" in fields and fields["ArrayTaskId"].isdigit():
                found[int(fields["ArrayTaskId"])] = fields
        return found

    def task_ids(self, job):
        """Every task id of an array job, those still pending too (scontrol shows them as one
        record, ArrayTaskId=5-15,17 or 1-16%4)."""
        p = self.sb.run([which("scontrol"), "-o", "show", "job", str(job)], timeout=15)
        ids = set()
        for spec in re.findall(r"\bArrayTaskId=(\S+)", p.stdout):
            for part in spec.split("%")[0].split(","):
                a, _, b = part.partition("-")
                if a.isdigit() and (not b or b.isdigit()):
                    ids.update(range(int(a), int(b or a) + 1))
        return ids

    def wait_done(self, job, expect, timeout):
        """Waits until every task of job has left the queue; fails unless task k ended in expect[k]
        (COMPLETED tasks with exit code 0:0)."""
        def done():
            t = self.tasks(job)
            extra = self.task_ids(job) - set(expect)
            if extra:
                fail(f"job {job} has tasks {sorted(extra)}, expected only {sorted(expect)}")
            return t if set(t) == set(expect) and all(v["JobState"] in FINAL_STATES for v in t.values()) else None
        t = wait_for(f"job {job} (tasks {sorted(expect)}) to finish", done, timeout=timeout, poll=0.3,
                     explain=lambda: f"; states {[(k, v['JobState']) for k, v in sorted(self.tasks(job).items())]}"
                                     f"{self.logs()}")
        for k, state in expect.items():
            got = t[k]["JobState"]
            if got != state or (state == "COMPLETED" and t[k].get("ExitCode") != "0:0"):
                fail(f"job {job} task {k}: {got} (exit code {t[k].get('ExitCode')}), expected {state}"
                     f"{self.logs()}")
        return t
