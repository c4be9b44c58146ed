"""The package's version is the project's (the top CMakeLists.txt's
project(VERSION)), its stubs import inside the package, and it installs with
pip from the build output into a fresh virtual environment."""
from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys

import pytest

import mugl_client
from conftest import BUILD_DIR, SOURCE_DIR


def project_version() -> str:
    text = (SOURCE_DIR / "CMakeLists.txt").read_text()
    match = re.search(r"^project\(\s*mugl_serve\s+VERSION\s+([0-9.]+)", text,
                      re.MULTILINE)
    assert match, "the top CMakeLists.txt has no project(... VERSION x.y.z)"
    return match.group(1)


def test_package_version_is_the_projects():
    assert mugl_client.__version__ == project_version()
    pyproject = (BUILD_DIR / "client/python/pyproject.toml").read_text()
    assert f'version = "{project_version()}"' in pyproject


def test_stubs_are_generated_inside_the_package():
    from mugl_client._proto import admin_pb2, motion_pb2
    assert motion_pb2.DESCRIPTOR.name == "mugl/v1/motion.proto"
    assert admin_pb2.DESCRIPTOR.dependencies[0] is motion_pb2.DESCRIPTOR
    folder = pathlib.Path(motion_pb2.__file__).parent
    for stub in folder.glob("*_pb2*.py"):
        assert not re.search(r"^(from|import) mugl\b", stub.read_text(),
                             re.MULTILINE), stub


def test_pip_installs_the_build_output(tmp_path):
    pytest.importorskip("ensurepip", reason="no venv support (Debian: "
                        "python3-venv)")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages",
                    str(venv)], check=True, timeout=60)
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "--quiet",
                    "--no-build-isolation", "--no-index",
                    str(BUILD_DIR / "client/python")],
                   check=True, timeout=120, cwd=tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run(
        [str(python), "-c",
         "import importlib.metadata as m, mugl_client, mugl_client.aio;"
         "print(mugl_client.__file__);"
         "print(m.version('mugl_client'), mugl_client.__version__)"],
        check=True, timeout=60, capture_output=True, text=True, env=env,
        cwd=tmp_path).stdout.split("\n")
    assert out[0].startswith(str(venv))
    assert out[1] == f"{project_version()} {project_version()}"
