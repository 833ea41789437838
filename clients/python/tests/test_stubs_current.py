"""The committed stubs must be what grpcio-tools generates from proto/ now."""

from __future__ import annotations

import filecmp
from pathlib import Path

# grpcio-tools is in requirements-test.txt: a missing one fails, not skips.
from grpc_tools import protoc

HERE = Path(__file__).resolve().parent
PKG_ROOT = HERE.parent
PROTO_ROOT = PKG_ROOT.parent.parent / "proto"
FILES = ["sessions_pb2.py", "sessions_pb2.pyi", "sessions_pb2_grpc.py"]


def test_stubs_are_current(tmp_path):
    include = Path(protoc.__file__).parent / "_proto"
    rc = protoc.main(
        [
            "grpc_tools.protoc",
            f"-I{PROTO_ROOT}",
            f"-I{include}",
            f"--python_out={tmp_path}",
            f"--grpc_python_out={tmp_path}",
            f"--pyi_out={tmp_path}",
            "dynmesh/v1/sessions.proto",
        ]
    )
    assert rc == 0, "protoc failed"
    stale = [
        name
        for name in FILES
        if not filecmp.cmp(tmp_path / "dynmesh/v1" / name, PKG_ROOT / "dynmesh/v1" / name, shallow=False)
    ]
    assert not stale, (
        f"stale generated stubs {stale}: run clients/python/regen_stubs.sh "
        "(with the grpcio-tools of requirements-test.txt) and commit them"
    )


def test_stubs_import_with_the_installed_runtime():
    from dynmesh.v1 import sessions_pb2, sessions_pb2_grpc

    assert sessions_pb2.DESCRIPTOR.package == "dynmesh.v1"
    assert hasattr(sessions_pb2_grpc, "SessionsStub")
    names = {m.name for m in sessions_pb2.DESCRIPTOR.services_by_name["Sessions"].methods}
    assert {"CreateAnalysis", "Get", "List", "Watch", "Cancel", "FetchArtifact"} <= names
