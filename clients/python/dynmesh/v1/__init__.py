"""Generated gRPC stubs of dynmesh.v1 (see regen_stubs.sh; do not edit)."""
