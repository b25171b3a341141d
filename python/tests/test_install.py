"""`pip install ./python` gives an importable client (Debian's pip, no
package index: --no-build-isolation with Debian's setuptools, --no-deps
since requests is Debian's)."""

import shutil
import subprocess
import sys
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1]


def test_pip_installs_the_client(tmp_path):
    has = subprocess.run([sys.executable, "-c", "import setuptools; import pip"], capture_output=True)
    if has.returncode != 0:
        pytest.skip("no pip or setuptools for this python3 (python3-pip, python3-setuptools)")
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src, ignore=shutil.ignore_patterns("tests", "build", "*.egg-info"))
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-build-isolation",
                    "--no-deps", "--no-index", "--target", str(target), str(src)], check=True)
    out = subprocess.run([sys.executable, "-c",
                          "import granserve, sys; print(granserve.__version__, granserve.__file__)"],
                         env={"PYTHONPATH": str(target)}, check=True, capture_output=True,
                         text=True, cwd=tmp_path).stdout
    assert out.startswith("0.1.0 ") and str(target) in out
