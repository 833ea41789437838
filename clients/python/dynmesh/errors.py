"""Exceptions of the dynmesh client."""

from __future__ import annotations

from typing import Optional

import grpc


class DynmeshError(Exception):
    """A call to the daemon failed.

    ``code`` is the gRPC status code name (``"INVALID_ARGUMENT"``,
    ``"NOT_FOUND"``, ``"FAILED_PRECONDITION"``, ``"UNAVAILABLE"``, ...) and
    ``message`` the daemon's text (for bad input it names the field).
    """

    def __init__(self, code: str, message: str, *, grpc_code: Optional[grpc.StatusCode] = None):
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message
        self.grpc_code = grpc_code

    @classmethod
    def from_rpc_error(cls, err: grpc.RpcError) -> "DynmeshError":
        code = err.code() if hasattr(err, "code") else None
        details = err.details() if hasattr(err, "details") else None
        name = code.name if code is not None else "UNKNOWN"
        return cls(name, details or str(err), grpc_code=code)


class SessionFailedError(DynmeshError):
    """A session ended as FAILED (raised by ``Session.wait``); ``session_id``
    names it and ``message`` is its error text."""

    def __init__(self, session_id: str, message: str):
        super().__init__("SESSION_FAILED", f"session {session_id} failed: {message}")
        self.session_id = session_id
        self.error = message
