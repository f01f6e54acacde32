"""What the package's tests share: the `myoflow` binary they run graphs with, and the repository.

`MYOFLOW_BIN` names the binary (built with `--features python`; `python/ci.sh` sets it). Without it the
tests that need a running graph fail, saying so: they never skip."""

import os
import socket
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def myoflow_bin():
    path = os.environ.get("MYOFLOW_BIN")
    if not path or not Path(path).is_file():
        pytest.fail("set MYOFLOW_BIN to a myoflow binary built with `--features python` "
                    "(python/ci.sh builds one and sets it)")
    return path


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(myoflow_bin, *args, timeout=120):
    """Runs `myoflow ARGS` to its end; fails the test with its stderr if it fails."""
    done = subprocess.run([myoflow_bin, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)
    if done.returncode != 0:
        pytest.fail(f"myoflow {' '.join(map(str, args))} exited {done.returncode}:\n{done.stderr}")
    return done
