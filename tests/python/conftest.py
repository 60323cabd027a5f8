# Shared fixtures of the module's tests: the CLI executable, the scenes folder and a runner for it.
import os
import subprocess

import pytest


def _required(name):
    value = os.environ.get(name)
    if not value:
        raise RuntimeError(f"{name} is not set: run these tests through ctest (tests/python/CMakeLists.txt)")
    return value


@pytest.fixture(scope="session")
def exe():
    return _required("SHADEDIFF_EXE")


@pytest.fixture(scope="session")
def scenes():
    return _required("SHADEDIFF_SCENES")


@pytest.fixture(scope="session")
def cli(exe):
    """Runs `shadediff ARGS...`; returns the CompletedProcess (text)."""
    def run(*args):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, timeout=120)
    return run
