"""A granserve for the tests: the binary of $GRANSERVE (ctest sets it) or
of ../build, on a free loopback port, stopped when the tests end."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))  # the package as it is in the tree

from granserve import Server  # noqa: E402


def granserve_binary() -> str:
    path = os.environ.get("GRANSERVE") or str(ROOT / "build" / "server" / "granserve")
    if not os.access(path, os.X_OK):
        pytest.exit(f"no granserve at {path}: build it, or set GRANSERVE", returncode=2)
    return path


@pytest.fixture(scope="session")
def server():
    proc = subprocess.Popen(
        [granserve_binary(), "--port", "0", "--web-root", str(ROOT / "web"),
         "--presets", str(ROOT / "assets" / "presets"), "--max-sessions", "64"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = proc.stdout.readline()  # "granserve listening on http://127.0.0.1:PORT"
    if "listening on" not in line:
        proc.kill()
        pytest.exit(f"granserve did not start: {line!r}", returncode=2)
    url = line.split("listening on", 1)[1].strip()
    yield Server(url)
    proc.terminate()
    proc.wait(timeout=60)
