"""What `shadediff bench` stores (docs/bench.md, "Outputs"), read back for the cluster tests: the job
files of a folder, a snapshot that tells whether a stored job was written again, the summary line a
run prints, and the comparison of two results folders.
"""
import csv
import hashlib
import json
import os
import re

from sandbox import fail

# The measured times (docs/bench.md, the last five columns): they differ between runs. Every other
# column is the same on every run of the same build.
TIMING_COLUMNS = {"ray_mrays_s", "ray_phong_mrays_s", "ray_ms", "raster_ms", "job_s"}

SUMMARY = re.compile(r"^bench (\S+): (\d+) jobs in shard (\d+)/(\d+): (\d+) run now, (\d+) already stored; "
                     r"raster: (\S+)$", re.M)


def job_files(folder):
    """The visible job files of a results folder (hidden names are writes cut short)."""
    jobs = os.path.join(folder, "jobs")
    if not os.path.isdir(jobs):
        return []
    return sorted(n for n in os.listdir(jobs) if n.endswith(".json") and not n.startswith("."))


def snapshot(folder):
    """{job file: (inode, mtime ns, size, sha256)}: a job written again gets a new inode (the write
    is a rename of a new file) and a new mtime."""
    snap = {}
    for name in job_files(folder):
        path = os.path.join(folder, "jobs", name)
        st = os.stat(path)
        with open(path, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        snap[name] = (st.st_ino, st.st_mtime_ns, st.st_size, digest)
    return snap


def check_untouched(before, folder, what):
    after = snapshot(folder)
    changed = [n for n, v in before.items() if after.get(n) != v]
    if changed:
        fail(f"{what}: {len(changed)} of the {len(before)} jobs stored before the kill were written again "
             f"(inode, mtime, size or content changed): {changed[:5]}")


def manifest_jobs(folder):
    with open(os.path.join(folder, "manifest.json")) as f:
        return json.load(f)["jobs"]


def shard_size(all_jobs, k, n):
    return sum(1 for i in range(len(all_jobs)) if i % n == k - 1)


def summaries(text):
    """{shard K: (jobs, run now, already stored, raster)} of the summary lines in text."""
    found = {}
    for m in SUMMARY.finditer(text):
        k = int(m.group(3))
        if k in found:
            fail(f"two summary lines for shard {k}:\n{text}")
        found[k] = (int(m.group(2)), int(m.group(5)), int(m.group(6)), m.group(7))
    return found


def _without_timings(row):
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}


def _json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: cannot read ({e})")


def _csv(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail(f"{path}: cannot read ({e})")
    if not rows:
        fail(f"{path}: empty")
    header = rows[0]
    keep = [i for i, c in enumerate(header) if c not in TIMING_COLUMNS]
    return [header[i] for i in keep], [[r[i] for i in keep] for r in rows[1:]]


def _first_difference(a, b):
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            if isinstance(x, dict) and isinstance(y, dict):
                keys = sorted(k for k in set(x) | set(y) if x.get(k) != y.get(k))
                return f"row {i}: " + ", ".join(f"{k}: {x.get(k)!r} vs {y.get(k)!r}" for k in keys[:6])
            return f"row {i}: {x!r} vs {y!r}"
    return f"{len(a)} rows vs {len(b)}"


def compare_results(merged, reference):
    """Fails unless merged holds the same jobs, rows and values (timings aside) as reference:
    results.json, results.csv, every job file, the manifest's job list and report.html."""
    ref_names, got_names = job_files(reference), job_files(merged)
    if ref_names != got_names:
        missing = sorted(set(ref_names) - set(got_names))
        extra = sorted(set(got_names) - set(ref_names))
        fail(f"{merged}/jobs: {len(got_names)} job files, the uninterrupted run {len(ref_names)}; "
             f"missing {missing[:5]}, extra {extra[:5]}")
    for name in ref_names:
        a = _json(os.path.join(reference, "jobs", name))
        b = _json(os.path.join(merged, "jobs", name))
        ra, rb = [_without_timings(r) for r in a.pop("rows")], [_without_timings(r) for r in b.pop("rows")]
        if a != b or ra != rb:
            fail(f"{merged}/jobs/{name} differs from the uninterrupted run's: "
                 f"{_first_difference(ra, rb) if ra != rb else 'job fields differ'}")
    a, b = _json(os.path.join(reference, "results.json")), _json(os.path.join(merged, "results.json"))
    if a["columns"] != b["columns"] or a["suite"] != b["suite"]:
        fail(f"{merged}/results.json: suite or columns differ from the uninterrupted run's")
    ra, rb = [_without_timings(r) for r in a["rows"]], [_without_timings(r) for r in b["rows"]]
    if ra != rb:
        fail(f"{merged}/results.json differs from the uninterrupted run's: {_first_difference(ra, rb)}")
    (ha, ca), (hb, cb) = _csv(os.path.join(reference, "results.csv")), _csv(os.path.join(merged, "results.csv"))
    if ha != hb or ca != cb:
        fail(f"{merged}/results.csv differs from the uninterrupted run's: "
             f"{'header' if ha != hb else _first_difference(ca, cb)}")
    if sorted(manifest_jobs(merged)) != sorted(manifest_jobs(reference)):
        fail(f"{merged}/manifest.json: the suite's job list differs from the uninterrupted run's")
    # The report shows no timings: it is the uninterrupted run's, byte for byte.
    try:
        with open(os.path.join(merged, "report.html"), "rb") as f, open(os.path.join(reference, "report.html"), "rb") as g:
            same = f.read() == g.read()
    except OSError as e:
        fail(f"{merged}/report.html: cannot read ({e})")
    if not same:
        fail(f"{merged}/report.html differs from the uninterrupted run's")
    return len(ra)
