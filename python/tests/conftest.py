"""Shared fixtures: a mini dataset made by bingrasp-gen once per test session.

The tools are found in $BINGRASP_BIN_DIR (set by ctest), else build/bin of the repository.
"""

import os
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "python"))


def bin_dir():
    return os.environ.get("BINGRASP_BIN_DIR", os.path.join(REPO, "build", "bin"))


def tool(name):
    path = os.path.join(bin_dir(), name)
    if not os.access(path, os.X_OK):
        pytest.fail("%s not found: build the project first (or set BINGRASP_BIN_DIR)" % path)
    return path


def run(args, **kw):
    """Runs a command, failing the test with its output when it exits non-zero."""
    p = subprocess.run(args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, **kw)
    if p.returncode != 0:
        pytest.fail("%s exited %d\nstdout:\n%s\nstderr:\n%s"
                    % (" ".join(args), p.returncode, p.stdout, p.stderr))
    return p


@pytest.fixture(scope="session")
def mini_dataset(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("mini") / "ds")
    run([tool("bingrasp-gen"), "--config", os.path.join(HERE, "tiny-gen.yaml"), "--out", out,
         "--jobs", "2"])
    return out
