"""The cluster recipes of docs/bench.md and README.md, run for real (CTest: pipe_cluster_*).

  cluster_test.py reference  one uninterrupted `shadediff bench --quick`, what the others compare with
  cluster_test.py docs       README's blocks are docs/bench.md's; the Kubernetes manifest is checked
                             and its command is the Slurm script's
  cluster_test.py slurm      a single-node Slurm runs the docs' job array and the merge that waits for
                             it; one task is cancelled by scancel mid-run, the merge says jobs are
                             missing, the same submission again resumes it; the merge then equals the
                             uninterrupted run
  cluster_test.py parallel   the same with the docs' GNU parallel block and a shard killed by SIGTERM

Every run prints what it checked; a failure is one message naming what failed (with the daemons'
log tails where they matter) and exit status 1. Nothing started is left running, also on failure.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import recipes  # noqa: E402
import store  # noqa: E402
from sandbox import Sandbox, TestFailure, fail, install_signal_handlers, marked_processes, tail, wait_for  # noqa: E402


def fresh(folder):
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    return folder


def test_env(args):
    """PATH finds the built shadediff (the recipes call it by name); the default suite is the source's."""
    os.environ["PATH"] = os.path.dirname(os.path.abspath(args.shadediff)) + os.pathsep + os.environ.get("PATH", "")
    os.environ["SHADEDIFF_BENCH_DIR"] = os.path.join(args.source, "bench")


def run_reference(args):
    out = args.reference
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.run([args.shadediff, "bench", "--quick", "--out", out], capture_output=True, text=True, timeout=400)
    if p.returncode != 0:
        fail(f"shadediff bench --quick --out {out}: exit status {p.returncode}\n{p.stdout}{p.stderr}")
    jobs = store.manifest_jobs(out)
    if len(store.job_files(out)) != len(jobs):
        fail(f"{out}: {len(store.job_files(out))} job files for the suite's {len(jobs)} jobs")
    print(f"reference: {len(jobs)} jobs stored in {out}")


# --- docs ---------------------------------------------------------------------------------------------

def check_docs(args):
    import yaml  # python3-yaml (scripts/setup.sh)
    r = recipes.Recipes(args.source)
    # The README prints the recipes, not variants of them.
    if not r.readme_blocks:
        fail(f"README.md, '{recipes.README_SECTION[1]}': no recipe block")
    for block in r.readme_blocks:
        if block not in r.docs_blocks:
            fail(f"README.md, '{recipes.README_SECTION[1]}': this block is not one of docs/bench.md's recipes "
                 f"(copy it from there):\n{block}")
    print(f"docs: README's {len(r.readme_blocks)} cluster blocks are docs/bench.md's")

    docs = list(yaml.safe_load_all(r.kubernetes))
    jobs = [d for d in docs if d and d.get("kind") == "Job"]
    claims = {d["metadata"]["name"]: d for d in docs if d and d.get("kind") == "PersistentVolumeClaim"}
    if len(jobs) != 1:
        fail(f"docs/bench.md Kubernetes manifest: {len(jobs)} Job documents, expected 1")
    job = jobs[0]
    spec = job.get("spec", {})
    want = {"apiVersion": (job.get("apiVersion"), "batch/v1"),
            "spec.completionMode": (spec.get("completionMode"), "Indexed"),
            "spec.completions": (spec.get("completions"), recipes.DOCS_SHARDS)}
    for key, (got, expected) in want.items():
        if got != expected:
            fail(f"docs/bench.md Kubernetes manifest: {key} is {got!r}, expected {expected!r}")
    if spec.get("parallelism", 1) < 1 or spec.get("suspend") or spec.get("backoffLimit", 6) < 1:
        fail(f"docs/bench.md Kubernetes manifest: parallelism {spec.get('parallelism')!r}, suspend "
             f"{spec.get('suspend')!r}, backoffLimit {spec.get('backoffLimit')!r}: no pod would run, or a failed one "
             f"would not start again to resume its shard")
    pod = spec["template"]["spec"]
    if pod.get("restartPolicy") not in ("OnFailure", "Never"):
        fail(f"docs/bench.md Kubernetes manifest: restartPolicy {pod.get('restartPolicy')!r} (a Job needs "
             f"OnFailure or Never)")
    (container,) = pod["containers"]
    command = container["command"]
    if command[:2] != ["sh", "-c"] or len(command) != 3:
        fail(f"docs/bench.md Kubernetes manifest: command {command!r} is not [sh, -c, TEXT]")
    if "JOB_COMPLETION_INDEX" not in command[2]:
        fail("docs/bench.md Kubernetes manifest: the command does not take the shard from JOB_COMPLETION_INDEX")
    pod_env = {e["name"]: str(e.get("value", "")) for e in container.get("env", [])}
    if "JOB_COMPLETION_INDEX" in pod_env:
        fail("docs/bench.md Kubernetes manifest: the container's env sets JOB_COMPLETION_INDEX, which the Job "
             "controller gives each pod")
    # The results folder the command writes is on a volume every pod shares.
    workdir = container.get("workingDir", "/")
    mounts = {m["mountPath"]: m["name"] for m in container.get("volumeMounts", [])}
    results = os.path.normpath(os.path.join(workdir, "results"))
    if results not in mounts:
        fail(f"docs/bench.md Kubernetes manifest: results/ (in workingDir {workdir}) is {results}, "
             f"which is no volumeMount ({sorted(mounts)})")
    # The command lines the text names (`sbatch bench.sbatch`, the merge line, in a pod from the Job's
    # workingDir) are the recipes'.
    allowed = (r.sbatch_submit, r.sbatch_merge, r.slurm_merge, f"cd {workdir} && {r.slurm_merge}")
    for (path, heading), cmd in r.prose_commands:
        if cmd not in allowed:
            fail(f"{path}, '{heading[3:]}': the text names `{cmd}`, which is none of the recipes' "
                 f"({', '.join(f'`{a}`' for a in allowed)})")
    volumes = {v["name"]: v for v in pod.get("volumes", [])}
    claim = volumes.get(mounts[results], {}).get("persistentVolumeClaim", {}).get("claimName")
    if claim not in claims or "ReadWriteMany" not in claims[claim]["spec"].get("accessModes", []):
        fail(f"docs/bench.md Kubernetes manifest: the results volume is not a ReadWriteMany "
             f"PersistentVolumeClaim of the manifest (claim {claim!r}): pods on other nodes would not share it")

    # The same command as the Slurm script: run both with a stand-in shadediff that prints its
    # arguments, for every index, and compare.
    stub_dir = fresh(os.path.join(args.workdir, "stub"))
    with open(os.path.join(stub_dir, "shadediff"), "w") as f:
        f.write('#!/bin/sh\necho "$@"\n')
    os.chmod(os.path.join(stub_dir, "shadediff"), 0o755)
    env = dict(os.environ, PATH=stub_dir + os.pathsep + os.environ["PATH"])

    def argv_of(script, extra_env):
        p = subprocess.run(["sh", "-c", script], capture_output=True, text=True, env={**env, **extra_env}, timeout=10)
        if p.returncode != 0:
            fail(f"sh -c {script!r}: exit status {p.returncode}: {p.stderr}")
        return p.stdout.strip()
    n = recipes.DOCS_SHARDS
    # The array's task ids are the shard numbers 1..n (a `%M` limit on running tasks aside).
    arrays = re.findall(r"^#SBATCH --array=(\S+)$", r.slurm_script, re.M)
    if [re.sub(r"%\d+$", "", a) for a in arrays] != [f"1-{n}"]:
        fail(f"docs/bench.md: the Slurm script's array is {arrays}, expected one `#SBATCH --array=1-{n}` "
             f"(task K runs shard K/{n})")
    slurm = [argv_of(r.slurm_script, {"SLURM_ARRAY_TASK_ID": str(k)}) for k in range(1, n + 1)]
    kube = [argv_of(command[2], {**pod_env, "JOB_COMPLETION_INDEX": str(i)}) for i in range(n)]
    if slurm != kube:
        diff = next(i for i in range(n) if slurm[i] != kube[i])
        fail(f"docs/bench.md: Kubernetes index {diff} runs `shadediff {kube[diff]}`, Slurm task {diff + 1} "
             f"`shadediff {slurm[diff]}`")
    expected = [f"bench --shard {k}/{n} --out results/shard-{k}" for k in range(1, n + 1)]
    if slurm != expected:
        fail(f"docs/bench.md: the Slurm tasks run {slurm[:2]}..., expected {expected[:2]}... "
             f"(shard K/{n} into results/shard-K)")
    # And the GNU parallel line: one command per shard, the same ones.
    with open(os.path.join(stub_dir, "hosts.txt"), "w") as f:
        f.write(":\n")
    p = subprocess.run(["sh", "-c", r.parallel], cwd=stub_dir, capture_output=True, text=True, env=env, timeout=60)
    if p.returncode != 0 or sorted(p.stdout.split("\n")[:-1]) != sorted(expected):
        fail(f"docs/bench.md: the GNU parallel line `{r.parallel}` runs {p.stdout.splitlines()[:2]}... "
             f"(exit status {p.returncode}{': ' + p.stderr if p.stderr else ''}), expected {expected[:2]}...")
    print(f"docs: the {len(r.prose_commands)} command lines the text names are the recipes'")
    print(f"docs: Kubernetes manifest is a batch/v1 Indexed Job of {n} completions on a ReadWriteMany volume; "
          f"its {n} pods run the Slurm tasks' commands (and GNU parallel's): shadediff {kube[0]} ... {kube[-1]}")


# --- shared by the scheduler tests --------------------------------------------------------------------

def shard_folder(run_dir, k):
    return os.path.join(run_dir, "results", f"shard-{k}")


def wait_mid_run(folder, size, what, alive, explain):
    """Waits until a shard has stored a quarter of its jobs; fails if it stored them all first.
    alive() fails when what runs the shards has died; explain() says where things stand."""
    want = max(1, size // 4)
    n = wait_for(f"{what} to store {want} jobs in {folder}/jobs",
                 lambda: alive() and len(store.job_files(folder)) >= want and len(store.job_files(folder)),
                 timeout=120, poll=0.02, explain=explain)
    if n >= size:
        fail(f"{what} stored all {size} of its jobs before it could be interrupted")
    return n


def check_resumed(summary, k, size, before, what):
    """The rerun of shard k ran exactly the jobs it had not stored, and none of the stored ones."""
    if k not in summary:
        fail(f"{what}: no summary line of the rerun of shard {k}")
    total, ran, stored, _ = summary[k]
    if (total, stored, ran) != (size, len(before), size - len(before)):
        fail(f"{what}: the rerun of shard {k} says {total} jobs, {ran} run now, {stored} already stored; "
             f"expected {size}, {size - len(before)} and {len(before)} (stored when it was killed)")


def check_first_runs(summary, sizes, skip, what):
    for k, size in sizes.items():
        if k == skip:
            continue
        if k not in summary or summary[k][:3] != (size, size, 0):
            fail(f"{what}: shard {k}: {summary.get(k, 'no summary line')}, expected {size} jobs, all run now")


def shard_processes(sb, k):
    """pids of the marked shadediff processes running shard k."""
    shard = f"{k}/{recipes.SHARDS}"
    found = []
    for pid, cmd in marked_processes(sb.marker_value).items():
        argv = cmd.split()
        if argv and os.path.basename(argv[0]) == "shadediff" and "--shard" in argv \
                and argv[argv.index("--shard") + 1] == shard:
            found.append(pid)
    return found


def gone(pids):
    def alive(pid):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().rsplit(")", 1)[1].split()[0] != "Z"
        except OSError:
            return False
    return not any(alive(p) for p in pids)


# The shard both scheduler tests interrupt.
INTERRUPTED = 3


# --- Slurm --------------------------------------------------------------------------------------------

MISSING = re.compile(r"^bench merge: (\d+) of (\d+) jobs of the suite are in no folder", re.M)


def check_merge_log(log, missing, total):
    """The merge's log counts `missing` of the suite's `total` jobs as in no folder (none: no such line)."""
    text = open(log, errors="replace").read()
    m = MISSING.search(text)
    got = (int(m.group(1)), int(m.group(2))) if m else (0, total)
    if got != (missing, total):
        fail(f"{log}: the merge says {got[0]} of {got[1]} jobs are in no folder, expected {missing} of {total}:\n"
             f"{tail(log)}")
    if f"bench merge: {total - missing} jobs from {recipes.SHARDS} folders" not in text:
        fail(f"{log}: no 'bench merge: {total - missing} jobs from {recipes.SHARDS} folders' line:\n{tail(log)}")
    return text


def run_slurm(args, sb):
    import slurm
    slurm.require_tools()
    r = recipes.Recipes(args.source)
    k = INTERRUPTED
    all_jobs = store.manifest_jobs(args.reference)
    sizes = {s: store.shard_size(all_jobs, s, recipes.SHARDS) for s in range(1, recipes.SHARDS + 1)}
    cluster = slurm.Cluster(sb, os.path.join(args.workdir, "slurm"))
    cluster.start()
    print(f"slurm: single node up ({cluster.conf})")

    run_dir = fresh(os.path.join(args.workdir, "shared"))
    with open(os.path.join(run_dir, r.script_name), "w") as f:
        f.write(recipes.adapt(r.slurm_script))
    # The docs' two lines in one shell, as a user types them; the echo tells the test the array's id.
    submit = f'{recipes.adapt(r.sbatch_submit)}\necho "array job $J"\n{recipes.adapt(r.sbatch_merge)}'

    def submit_both():
        ids = cluster.submit_block(submit, run_dir)
        if len(ids) != 2:
            fail(f"`{submit}`: expected the array's job id and the merge's, got {ids}")
        return ids
    job, merge = submit_both()
    print(f"slurm: `{submit}` -> array job {job}, merge job {merge}; script:\n" + recipes.adapt(r.slurm_script))

    folder = shard_folder(run_dir, k)
    wait_mid_run(folder, sizes[k], f"Slurm task {job}_{k}", cluster.alive_or_fail,
                 lambda: f"; tasks {[(t, v['JobState']) for t, v in sorted(cluster.tasks(job).items())]}"
                         f"{cluster.logs()}")
    # Its process, found before scancel: the snapshot below waits for it to end, so no job it was
    # writing can land after the snapshot.
    pids = wait_for(f"shard {k}'s shadediff process", lambda: shard_processes(sb, k), timeout=10)
    sb.run([slurm.which("scancel"), f"{job}_{k}"], what=f"scancel {job}_{k}")
    expect = {s: "COMPLETED" for s in sizes}
    expect[k] = "CANCELLED"
    cluster.wait_done(job, expect, timeout=180)
    wait_for(f"shard {k}'s shadediff (pid {pids}) to end after scancel", lambda: gone(pids), timeout=30)
    before = store.snapshot(folder)
    if not 1 <= len(before) < sizes[k]:
        fail(f"Slurm task {job}_{k}: {len(before)} of {sizes[k]} jobs stored when scancel ended it")
    print(f"slurm: scancel {job}_{k} ended task {k} (CANCELLED) with {len(before)} of its {sizes[k]} jobs "
          f"stored; tasks {[s for s in sizes if s != k]} COMPLETED")

    first = ""
    for s in sizes:
        if s != k:
            first += open(os.path.join(run_dir, f"slurm-{job}_{s}.out"), errors="replace").read()
    check_first_runs(store.summaries(first), sizes, k, f"job {job}")

    # afterany: the merge ran although a task was cancelled, and its log says the run is incomplete.
    f = cluster.wait_job(merge, timeout=60)
    if f.get("JobState") not in ("COMPLETED", "FAILED"):  # exit 0 today; an incomplete merge may fail one day
        fail(f"merge job {merge}: {f.get('JobState')} (exit code {f.get('ExitCode')}), expected it to run")
    log = os.path.join(run_dir, f"slurm-{merge}.out")
    check_merge_log(log, sizes[k] - len(before), len(all_jobs))
    print(f"slurm: merge job {merge} ran after the array and says {sizes[k] - len(before)} of {len(all_jobs)} "
          f"jobs are in no folder ({log})")

    # The repair the docs give: the same two lines again.
    again, merge = submit_both()
    cluster.wait_done(again, {s: "COMPLETED" for s in sizes}, timeout=120)
    text = "".join(open(os.path.join(run_dir, f"slurm-{again}_{s}.out"), errors="replace").read() for s in sizes)
    summary = store.summaries(text)
    check_resumed(summary, k, sizes[k], before, f"the resubmitted array (job {again})")
    if f"resuming: {len(before)} of {sizes[k]} jobs already stored" not in text:
        fail(f"job {again}: no 'resuming: {len(before)} of {sizes[k]} jobs already stored' line:\n{text}")
    for s, size in sizes.items():
        if s != k and summary.get(s, (None,))[:3] != (size, 0, size):
            fail(f"job {again}: shard {s}: {summary.get(s, 'no summary line')}, expected {size} jobs, all "
                 f"already stored")
    store.check_untouched(before, folder, f"the resubmitted array (job {again})")
    print(f"slurm: the same two lines again -> array job {again}: shard {k} resumed and ran the "
          f"{sizes[k] - len(before)} missing jobs (the {len(before)} stored ones kept their inodes, mtimes and "
          f"contents), the others ran none")
    f = cluster.wait_job(merge, timeout=60)
    if f.get("JobState") != "COMPLETED" or f.get("ExitCode") != "0:0":
        fail(f"merge job {merge}: {f.get('JobState')} (exit code {f.get('ExitCode')}), expected COMPLETED 0:0")
    check_merge_log(os.path.join(run_dir, f"slurm-{merge}.out"), 0, len(all_jobs))
    rows = store.compare_results(os.path.join(run_dir, "results", "all"), args.reference)
    print(f"slurm: merge job {merge}: no job in no folder; {rows} rows, equal to the uninterrupted run's "
          f"(timings aside)")


# --- GNU parallel -------------------------------------------------------------------------------------

def run_parallel(args, sb):
    if not shutil.which("parallel"):
        fail("GNU parallel is not installed: the Debian package parallel is in scripts/setup.sh's list; "
             "run `bash scripts/setup.sh build`")
    r = recipes.Recipes(args.source)
    k = INTERRUPTED
    all_jobs = store.manifest_jobs(args.reference)
    sizes = {s: store.shard_size(all_jobs, s, recipes.SHARDS) for s in range(1, recipes.SHARDS + 1)}
    run_dir = fresh(os.path.join(args.workdir, "shared"))
    if "--sshloginfile hosts.txt" in r.parallel:
        with open(os.path.join(run_dir, "hosts.txt"), "w") as f:
            f.write(":\n")  # GNU parallel's name for this machine
    command = recipes.adapt(r.parallel_block)  # the shards, then the merge if none failed
    log = os.path.join(args.workdir, "parallel.log")
    p = sb.start("parallel", ["sh", "-c", command], cwd=run_dir, log=log)
    print(f"parallel: `{command}` (hosts.txt: ':')")

    folder = shard_folder(run_dir, k)
    def parallel_alive():
        if p.poll() is not None:
            fail(f"GNU parallel ended (exit status {p.returncode}) before shard {k} was interrupted:\n{tail(log)}")
        return True
    wait_mid_run(folder, sizes[k], f"GNU parallel's shard {k}", parallel_alive, lambda: f":\n{tail(log)}")
    pids = wait_for(f"shard {k}'s shadediff process", lambda: shard_processes(sb, k), timeout=10)
    for pid in pids:
        os.kill(pid, signal.SIGTERM)
    wait_for(f"shard {k}'s shadediff to end after SIGTERM", lambda: gone(pids), timeout=15, poll=0.005)
    before = store.snapshot(folder)
    if not 1 <= len(before) < sizes[k]:
        fail(f"GNU parallel's shard {k}: {len(before)} of {sizes[k]} jobs stored when SIGTERM ended it")
    print(f"parallel: SIGTERM to shard {k} (pid {pids}) with {len(before)} of its {sizes[k]} jobs stored")
    try:
        rc = p.wait(timeout=180)
    except subprocess.TimeoutExpired:
        fail(f"GNU parallel did not finish within 180 s:\n{tail(log)}")
    if rc != 0:
        fail(f"`{command}`: exit status {rc}:\n{tail(log)}")
    text = open(log, errors="replace").read()
    summary = store.summaries(text)
    check_first_runs(summary, sizes, k, "GNU parallel")
    check_resumed(summary, k, sizes[k], before, f"GNU parallel's retry of shard {k} ({log})")
    store.check_untouched(before, folder, f"GNU parallel's retry of shard {k}")
    print(f"parallel: --retries ran shard {k} again: resumed, ran the {sizes[k] - len(before)} missing jobs; "
          f"the {len(before)} stored ones kept their inodes, mtimes and contents")
    check_merge_log(log, 0, len(all_jobs))
    rows = store.compare_results(os.path.join(run_dir, "results", "all"), args.reference)
    print(f"parallel: then `{r.parallel_merge}`: no job in no folder; {rows} rows, equal to the uninterrupted "
          f"run's (timings aside)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["reference", "docs", "slurm", "parallel"])
    ap.add_argument("--shadediff", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--workdir", required=True, help="this test's temporary folder (emptied first)")
    ap.add_argument("--reference", required=True, help="the uninterrupted run's results folder")
    args = ap.parse_args()
    args.workdir = os.path.abspath(args.workdir)
    args.reference = os.path.abspath(args.reference)
    test_env(args)
    install_signal_handlers()
    try:
        if args.what == "reference":
            run_reference(args)
            return 0
        fresh(args.workdir)
        if args.what == "docs":
            check_docs(args)
            return 0
    except (TestFailure, recipes.RecipeError) as e:
        print(f"FAILED ({args.what}): {e}", file=sys.stderr)
        return 1
    # slurmstepd gives a job's steps a fresh environment that keeps SLURM_CONF: that marks them too.
    sb = Sandbox(args.workdir, also=[f"SLURM_CONF={os.path.join(args.workdir, 'slurm', 'slurm.conf')}"])
    status = 0
    try:
        (run_slurm if args.what == "slurm" else run_parallel)(args, sb)
    except (TestFailure, recipes.RecipeError) as e:
        print(f"FAILED ({args.what}): {e}", file=sys.stderr)
        status = 1
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)  # the cleanup runs to its end
        left = sb.stop()
    if left:
        print(f"FAILED ({args.what}): processes still running after the cleanup:{left}", file=sys.stderr)
        return 1
    print(f"{args.what}: every process the test started has ended")
    return status


if __name__ == "__main__":
    sys.exit(main())
