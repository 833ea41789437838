#!/usr/bin/env bash
# Regenerates the gRPC stubs of the Python client from proto/ (commit them).
# Needs grpcio-tools at the version pinned in requirements-test.txt.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
proto_root="$(cd "$here/../../proto" && pwd)"
python="${PYTHON:-python3}"
"$python" -m grpc_tools.protoc -I "$proto_root" \
  --python_out="$here" --grpc_python_out="$here" --pyi_out="$here" \
  dynmesh/v1/sessions.proto
echo "regenerated $here/dynmesh/v1/sessions_pb2{.py,.pyi,_grpc.py}"
