"""Fixtures of the Python client's tests (tests/client/python): the paths
ctest passes in the environment, the published weights (the tests skip when
they are absent) and one real mugl-server per test file on 127.0.0.1, port 0,
with an admin token.

Environment (set by tests/client/python/tests.cmake): MUGL_BUILD_DIR,
MUGL_SOURCE_DIR, MUGL_SHARED_DIR, PYTHONPATH (the build tree's package);
optional MUGL_CHECKPOINT.

A run in which every test was skipped exits 77, which ctest reports as
skipped (SKIP_RETURN_CODE), with pytest's -rs lines saying why.
"""
from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

from server_process import ServerProcess

SKIPPED_EXIT_CODE = 77

SOURCE_DIR = pathlib.Path(os.environ.get(
    "MUGL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[3]))
BUILD_DIR = pathlib.Path(os.environ.get("MUGL_BUILD_DIR",
                                        SOURCE_DIR / "build"))
SHARED_DIR = pathlib.Path(os.environ.get(
    "MUGL_SHARED_DIR", SOURCE_DIR.parent / "shared" / "mugl-official"))

ADMIN_TOKEN = "python-test-token-1234"


def pytest_sessionfinish(session, exitstatus):
    # 0: every test passed or skipped; NO_TESTS_COLLECTED: the module itself
    # was skipped (pytest.importorskip at its top).
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None or exitstatus not in (pytest.ExitCode.OK,
                                              pytest.ExitCode.NO_TESTS_COLLECTED):
        return
    passed = len(reporter.stats.get("passed", []))
    skipped = len(reporter.stats.get("skipped", []))
    if passed == 0 and skipped > 0:
        session.exitstatus = SKIPPED_EXIT_CODE


def binary(relative: str) -> pathlib.Path:
    path = BUILD_DIR / relative
    if not os.access(path, os.X_OK):
        pytest.skip(f"{path} is not built")
    return path


@pytest.fixture(scope="session")
def checkpoint(tmp_path_factory) -> pathlib.Path:
    """The published weights: MUGL_CHECKPOINT, weights/mugl-official-199.mugl
    (scripts/fetch-weights), or imported from ../shared/mugl-official."""
    given = os.environ.get("MUGL_CHECKPOINT")
    path = pathlib.Path(given) if given else (
        SOURCE_DIR / "weights" / "mugl-official-199.mugl")
    if path.is_file():
        return path
    importer = BUILD_DIR / "tools" / "mugl-import"
    if (SHARED_DIR / "model_199.pt").is_file() and os.access(importer,
                                                             os.X_OK):
        out = tmp_path_factory.mktemp("weights") / "mugl.mugl"
        subprocess.run([str(importer), "--release", str(SHARED_DIR), "--out",
                        str(out)], check=True, timeout=120,
                       stdout=subprocess.DEVNULL)
        return out
    pytest.skip("no published weights: weights/mugl-official-199.mugl is "
                "absent (scripts/fetch-weights makes it) and so is "
                f"{SHARED_DIR}/model_199.pt")


@pytest.fixture(scope="session")
def server(checkpoint, tmp_path_factory):
    """A mugl-server on the published weights, with an admin token."""
    folder = tmp_path_factory.mktemp("server")
    token_file = folder / "admin-token"
    token_file.write_text(ADMIN_TOKEN + "\n")
    process = ServerProcess(str(binary("server/mugl-server")),
                            str(checkpoint), str(folder / "server.log"),
                            [f"--admin_token_file={token_file}"])
    yield process
    process.stop()


@pytest.fixture(scope="session")
def client(server):
    import mugl_client
    with mugl_client.Client(server.target, timeout_s=60) as c:
        yield c


@pytest.fixture(scope="session")
def model_info(client):
    return client.model_info()
