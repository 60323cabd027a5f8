"""The cluster recipes as the docs print them: the fenced blocks of docs/bench.md's "Spreading a sweep
over a cluster" and of README.md's cluster section, taken apart into the commands the tests run.

The tests run the text as written with two changes, both stated in docs/bench.md: the shard count 16
becomes SHARDS (4: the quick suite's 68 jobs on a 2-core node) and `--quick` follows `bench`.
"""
import re

DOCS_SECTION = ("docs/bench.md", "## Spreading a sweep over a cluster")
README_SECTION = ("README.md", "## The accuracy benchmark on a cluster")
DOCS_SHARDS = 16  # the count the docs' recipes use
SHARDS = 4        # the count the tests run


class RecipeError(Exception):
    pass


def section(source_dir, where):
    """The text of one `## ` section of a markdown file (heading line to the next `## `)."""
    path, heading = where
    with open(f"{source_dir}/{path}", encoding="utf-8") as f:
        text = f.read()
    start = text.find("\n" + heading + "\n")
    if start < 0:
        raise RecipeError(f"{path}: no section '{heading}'")
    end = text.find("\n## ", start + len(heading) + 2)
    return text[start:] if end < 0 else text[start:end]


def fenced_blocks(text):
    """[(language, body)] of the ``` blocks in text, in order."""
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^```(\w*)\n(.*?)^```$", text, re.S | re.M)]


def inline_commands(text):
    """The `code spans` of text outside its fenced blocks that name a command line: `sbatch ...` or
    `... shadediff bench merge DIRS...` (white space, line breaks too, as one space)."""
    prose = re.sub(r"^```.*?^```$", "", text, flags=re.S | re.M)
    spans = [re.sub(r"\s+", " ", s).strip() for s in re.findall(r"`([^`]+)`", prose)]
    return [s for s in spans if s.startswith("sbatch ") or re.search(r"shadediff bench merge \S", s)]


def commands(block):
    """The shell commands of a block: backslash-continued lines joined, blank lines dropped."""
    joined = re.sub(r"\\\n\s*", "", block)
    return [line.strip() for line in joined.splitlines() if line.strip()]


def one(blocks, what, pred):
    found = [b for b in blocks if pred(b)]
    if len(found) != 1:
        raise RecipeError(f"{DOCS_SECTION[0]}: expected one {what} block in '{DOCS_SECTION[1]}', found {len(found)}")
    return found[0]


def adapt(text):
    """The docs' text as the tests run it: SHARDS for 16, `--quick` after every `shadediff bench` that
    runs shards (not after `bench merge`)."""
    adapted = re.sub(rf"\b{DOCS_SHARDS}\b", str(SHARDS), text)
    return re.sub(r"\bshadediff bench (?!merge\b)", "shadediff bench --quick ", adapted)


class Recipes:
    """Every recipe of docs/bench.md's cluster section, as written there (not yet adapted)."""

    def __init__(self, source_dir):
        docs = section(source_dir, DOCS_SECTION)
        blocks = [body for _, body in fenced_blocks(docs)]
        self.docs_blocks = blocks
        self.slurm_script = one(blocks, "Slurm script", lambda b: "#SBATCH --array=" in b)
        slurm_cmds = commands(one(blocks, "sbatch commands", lambda b: "sbatch --parsable " in b))
        self.sbatch_submit = self._line(slurm_cmds, r"J=\$\(sbatch --parsable \S+\)", "the sbatch submit line")
        self.sbatch_merge = self._line(slurm_cmds, r"sbatch --dependency=\S+ ", "the sbatch line of the merge")
        self.script_name = re.match(r"J=\$\(sbatch --parsable (\S+)\)", self.sbatch_submit).group(1)
        wrapped = re.search(r"--wrap '([^']+)'$", self.sbatch_merge)
        if not wrapped or not wrapped.group(1).startswith("shadediff bench merge "):
            raise RecipeError(f"{DOCS_SECTION[0]}: the merge's sbatch line `{self.sbatch_merge}` does not end in "
                              f"--wrap 'shadediff bench merge ...'")
        self.slurm_merge = wrapped.group(1)
        self.kubernetes = one(blocks, "Kubernetes (yaml)", lambda b: "kind: Job" in b)
        par_cmds = commands(one(blocks, "GNU parallel", lambda b: "| parallel " in b))
        line = self._line(par_cmds, r"seq \d+ \| parallel ", "the GNU parallel line")
        self.parallel_merge = self._line(par_cmds, r"shadediff bench merge ", "the merge line after parallel")
        # parallel's exit status is the number of shards that failed: the merge runs only after none did.
        bare = [re.sub(r"\s+#.*$", "", c) for c in par_cmds]
        if not line.endswith(" &&") or bare.index(line) + 1 != bare.index(self.parallel_merge):
            raise RecipeError(f"{DOCS_SECTION[0]}: the GNU parallel line does not end in `&&` followed by the "
                              f"merge line (a merge after failed shards would look like a finished run)")
        self.parallel = line[:-len(" &&")]  # the shards' commands
        self.parallel_block = f"{line}\n{self.parallel_merge}"  # as the docs run it: merge if parallel succeeded
        if self.parallel_merge != self.slurm_merge:
            raise RecipeError(f"{DOCS_SECTION[0]}: the Slurm and GNU parallel merge lines differ:\n"
                              f"  {self.slurm_merge}\n  {self.parallel_merge}")
        for name, text in (("Slurm script", self.slurm_script), ("GNU parallel line", self.parallel)):
            if not re.search(rf"\b{DOCS_SHARDS}\b", text):
                raise RecipeError(f"{DOCS_SECTION[0]}: the {name} does not use {DOCS_SHARDS} shards")
        readme = section(source_dir, README_SECTION)
        self.readme_blocks = [body for _, body in fenced_blocks(readme)]
        self.prose_commands = [(DOCS_SECTION, c) for c in inline_commands(docs)]
        self.prose_commands += [(README_SECTION, c) for c in inline_commands(readme)]

    @staticmethod
    def _line(cmds, pattern, what):
        found = [c for c in cmds if re.match(pattern, c)]
        if len(found) != 1:
            raise RecipeError(f"{DOCS_SECTION[0]}: expected one line for {what}, found {len(found)} in {cmds}")
        return re.sub(r"\s+#.*$", "", found[0])  # an end-of-line comment is the docs' note, not the command

    def slurm_shard_command(self):
        """The script's `shadediff bench` line, the command every task runs."""
        lines = [l for l in commands(self.slurm_script) if l.startswith("shadediff bench ")]
        if len(lines) != 1:
            raise RecipeError(f"{DOCS_SECTION[0]}: the Slurm script has {len(lines)} `shadediff bench` lines")
        return lines[0]
