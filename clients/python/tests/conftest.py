"""Fixtures: a real dynmeshd on a free port, and a copy of 3 camel frames.

The daemon binary is $DYNMESH_DAEMON_BIN, else target/debug/dynmeshd, else
target/release/dynmeshd of the workspace. Tests that need it FAIL (not skip)
when it is missing.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from dynmesh import Client

REPO = Path(__file__).resolve().parents[3]
EXAMPLE_SCENE = REPO / "examples" / "Mesh_models" / "scene1"
N_FRAMES = 3
LISTEN_RE = re.compile(r"dynmeshd listening on (\S+)")


def daemon_binary() -> Path:
    env = os.environ.get("DYNMESH_DAEMON_BIN")
    candidates = [Path(env)] if env else []
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    candidates += [target / "debug" / "dynmeshd", target / "release" / "dynmeshd"]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    pytest.fail(
        "dynmeshd binary not found (looked at "
        + ", ".join(str(c) for c in candidates)
        + "); build it with `cargo build -p dynmeshd` or set DYNMESH_DAEMON_BIN",
        pytrace=False,
    )


@pytest.fixture(scope="session")
def root(tmp_path_factory) -> Path:
    """The daemon's allowed root, with Mesh_models/scene1/model_{0,1,2}.obj."""
    base = tmp_path_factory.mktemp("dynmesh")
    scene = base / "Mesh_models" / "scene1"
    scene.mkdir(parents=True)
    for i in range(N_FRAMES):
        shutil.copyfile(EXAMPLE_SCENE / f"model_{i}.obj", scene / f"model_{i}.obj")
    return base


@pytest.fixture(scope="session")
def daemon(root):
    """A running dynmeshd; yields its address."""
    binary = daemon_binary()
    data_dir = root / "daemon-data"
    data_dir.mkdir()
    log_path = root / "dynmeshd.log"
    log = open(log_path, "wb")
    proc = subprocess.Popen(
        [
            str(binary),
            "--listen",
            "127.0.0.1:0",
            "--data-dir",
            str(data_dir),
            "--allow-root",
            str(root),
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
    )
    addr = None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        m = LISTEN_RE.search(log_path.read_text(errors="replace"))
        if m:
            addr = m.group(1)
            break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    if addr is None:
        proc.kill()
        proc.wait()
        log.close()
        pytest.fail(
            f"dynmeshd ({binary}) did not print 'dynmeshd listening on ADDR' "
            f"(exit {proc.returncode}); its output:\n{log_path.read_text(errors='replace')}",
            pytrace=False,
        )
    yield addr
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    log.close()


@pytest.fixture
def client(daemon, root, monkeypatch):
    """A Client of the test daemon, with the current directory in its root
    (run_pipeline sends os.getcwd() as base_dir)."""
    monkeypatch.chdir(root)
    with Client(daemon) as c:
        yield c


def obj_vertex_count(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for line in f if line.startswith(b"v "))
