"""cmake --install puts the module where Debian's Python finds it under the prefix."""

import os
import pathlib
import subprocess
import sys

import pytest

from conftest import ROOT

BUILD = pathlib.Path(os.environ.get("INTMAN_BUILD_DIR", ROOT / "build"))
SITE = os.environ.get("INTMAN_PYTHON_INSTALL_DIR",
                      f"lib/python{sys.version_info.major}.{sys.version_info.minor}/dist-packages")


def test_the_installed_module_imports_and_runs(tmp_path):
    if not (BUILD / "CMakeCache.txt").exists():
        pytest.fail(f"{BUILD} is not a build directory (INTMAN_BUILD_DIR names it)")
    subprocess.run(["cmake", "--install", str(BUILD), "--component", "python", "--prefix",
                    str(tmp_path)], check=True, capture_output=True)
    site = tmp_path / SITE
    assert (site / "intman" / "__init__.py").exists()
    code = ("import intman; r = intman.run('sim-2', seed=7, rate=0.1, duration=20.0, warmup=5.0);"
            " print(intman.__file__); print(r.summary['counted_robots'])")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       cwd=tmp_path, timeout=60)
    assert p.returncode == 0, p.stderr
    where, counted = p.stdout.split()
    assert where == str(site / "intman" / "__init__.py") and int(counted) > 0
