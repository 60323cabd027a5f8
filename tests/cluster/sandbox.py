"""Processes a cluster test starts, and the guarantee that none of them outlives it.

Every child gets the environment variable SHADEDIFF_CLUSTER_TEST=<its work folder> (the marker); it
passes to everything they start in turn (the daemons' helpers, the batch jobs, the shards). At the
end, on success or failure, the sandbox stops its children's process groups, then kills every
process that still carries the marker, and fails when one is left. A reaper process forked at the
start does the same if the test itself is killed (a CTest timeout) before it can clean up.
"""
import os
import signal
import subprocess
import sys
import time

MARKER = "SHADEDIFF_CLUSTER_TEST"


class TestFailure(Exception):
    pass


def fail(message):
    raise TestFailure(message)


def tail(path, lines=25):
    try:
        with open(path, errors="replace") as f:
            text = f.read().splitlines()
    except OSError as e:
        return f"    ({path}: {e.strerror})"
    return "\n".join(f"    {l}" for l in text[-lines:]) or f"    ({path} is empty)"


def marked_processes(marker_value, exclude=(), also=()):
    """{pid: command line} of the live processes whose environment holds the marker (or one of the
    NAME=VALUE strings in also: slurmstepd starts its job steps with a new environment)."""
    needles = [b"\0" + f"{MARKER}={marker_value}".encode() + b"\0"]
    needles += [b"\0" + a.encode() + b"\0" for a in also]
    found = {}
    for name in os.listdir("/proc"):
        if not name.isdigit() or int(name) in exclude:
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as f:
                env = f.read() + b"\0"
            if not any(n in b"\0" + env for n in needles):
                continue
            with open(f"/proc/{name}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                    continue  # a zombie is already dead: only its parent's wait is missing
            with open(f"/proc/{name}/cmdline", "rb") as f:
                found[int(name)] = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:
            continue  # gone meanwhile
    return found


def kill_marked(marker_value, exclude=(), also=(), timeout=10):
    """SIGKILL every marked process until none is left; returns those still alive after timeout."""
    deadline = time.monotonic() + timeout
    while True:
        left = marked_processes(marker_value, exclude, also)
        if not left or time.monotonic() > deadline:
            return left
        for pid in left:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.1)


def _reap_after(parent, marker_value, also, log):
    """The reaper's body: wait for the test process to end, then kill what it left."""
    os.setsid()
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)  # CTest reads the test's output until every writer has closed it
    try:
        while os.getppid() == parent:
            time.sleep(0.2)
        found = marked_processes(marker_value, (os.getpid(),), also)
        left = kill_marked(marker_value, exclude=(os.getpid(),), also=also)
        with open(log, "a") as f:
            f.write(f"reaper: test process {parent} ended; killed {sorted(found) or 'none'}, "
                    f"left running {sorted(left) or 'none'}\n")
    finally:
        os._exit(0)


class Sandbox:
    def __init__(self, workdir, also=()):
        """also: NAME=VALUE strings that mark a process as this test's too (see marked_processes)."""
        self.workdir = workdir
        self.also = tuple(also)
        self.marker_value = workdir
        self.children = []  # (name, Popen), in start order
        self.first = []     # callables run at the start of stop(), before the children are stopped
        self.finally_ = []  # callables run at the end of stop()
        self.env = dict(os.environ)
        self.env[MARKER] = self.marker_value
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            _reap_after(os.getppid(), self.marker_value, self.also, os.path.join(workdir, "reaper.log"))
        self.reaper = pid

    def start(self, name, argv, cwd=None, log=None):
        """A long-running child in its own process group, its output in log (default WORKDIR/NAME.log)."""
        log = log or os.path.join(self.workdir, f"{name}.log")
        with open(log, "ab") as out:
            p = subprocess.Popen(argv, cwd=cwd or self.workdir, env=self.env, stdin=subprocess.DEVNULL,
                                 stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        self.children.append((name, p))
        return p

    def on_stop(self, fn, first=False):
        (self.first if first else self.finally_).append(fn)

    def run(self, argv, cwd=None, timeout=30, check=True, what=None):
        """A short command; its output, or a failure naming it and what it printed."""
        what = what or " ".join(argv)
        try:
            p = subprocess.run(argv, cwd=cwd or self.workdir, env=self.env, stdin=subprocess.DEVNULL,
                               capture_output=True, text=True, timeout=timeout, start_new_session=True)
        except subprocess.TimeoutExpired:
            fail(f"{what}: no answer within {timeout} s")
        if check and p.returncode != 0:
            fail(f"{what}: exit status {p.returncode}\n{p.stdout}{p.stderr}")
        return p

    def stop(self):
        """Stop every child (SIGTERM to its group, SIGKILL after 5 s), then every marked process.
        Returns a description of what could not be stopped (empty when nothing is left)."""
        for fn in self.first:
            try:
                fn()
            except Exception as e:  # the rest of the cleanup runs regardless
                print(f"cleanup: {e}", file=sys.stderr)
        for name, p in reversed(self.children):
            for sig, grace in ((signal.SIGTERM, 5), (signal.SIGKILL, 5)):
                try:
                    os.killpg(p.pid, sig)
                except OSError:
                    pass
                try:
                    p.wait(timeout=grace)
                    break
                except subprocess.TimeoutExpired:
                    continue
        left = kill_marked(self.marker_value, exclude=(os.getpid(), self.reaper), also=self.also)
        try:
            os.kill(self.reaper, signal.SIGKILL)
            os.waitpid(self.reaper, 0)
        except OSError:
            pass
        for fn in self.finally_:
            fn()
        return "".join(f"\n  {pid}: {cmd}" for pid, cmd in sorted(left.items()))


def wait_for(what, pred, timeout, poll=0.05, explain=lambda: ""):
    """pred()'s first true value, or a failure naming what was awaited."""
    deadline = time.monotonic() + timeout
    while True:
        value = pred()
        if value:
            return value
        if time.monotonic() > deadline:
            fail(f"timed out after {timeout} s waiting for {what}{explain()}")
        time.sleep(poll)


def install_signal_handlers():
    """SIGTERM, SIGINT and SIGHUP end the test through its cleanup, like a failure."""
    def handler(signum, _frame):
        raise TestFailure(f"stopped by signal {signal.Signals(signum).name}")
    for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(s, handler)
