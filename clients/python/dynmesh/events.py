"""Session events as plain dataclasses (see ``Session.watch``).

Every event has ``seq`` (its sequence number in the session's log, from 1),
``time_unix_ms`` and ``kind``: ``'state'``, ``'progress'``, ``'metric_row'``,
``'log'`` or ``'artifact'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Optional, Union

from .v1 import sessions_pb2 as pb


def state_name(value: int) -> str:
    """'RUNNING' for SESSION_STATE_RUNNING, and so on."""
    try:
        name = pb.SessionState.Name(value)
    except ValueError:
        return f"UNKNOWN_{value}"
    return name.removeprefix("SESSION_STATE_")


#: States after which a session does not change any more.
FINAL_STATES = frozenset({"COMPLETED", "FAILED", "CANCELLED", "INTERRUPTED"})


@dataclass(frozen=True)
class StateEvent:
    kind: ClassVar[str] = "state"
    seq: int
    time_unix_ms: int
    state: str
    message: str

    @property
    def is_final(self) -> bool:
        return self.state in FINAL_STATES


@dataclass(frozen=True)
class ProgressEvent:
    kind: ClassVar[str] = "progress"
    seq: int
    time_unix_ms: int
    scene: str
    stage: str
    done: int
    total: int
    #: Seconds left; None when the daemon does not know.
    eta_seconds: Optional[float]

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0


@dataclass(frozen=True)
class MetricRowEvent:
    kind: ClassVar[str] = "metric_row"
    seq: int
    time_unix_ms: int
    scene: str
    table: str
    frame: str
    frame_index: int
    columns: tuple[str, ...]
    #: NaN where undefined; booleans as 0.0/1.0.
    values: tuple[float, ...]

    def as_dict(self) -> dict[str, float]:
        """The row as ``{column: value}``."""
        return dict(zip(self.columns, self.values))

    def __getitem__(self, column: str) -> float:
        return self.as_dict()[column]


@dataclass(frozen=True)
class LogEvent:
    kind: ClassVar[str] = "log"
    seq: int
    time_unix_ms: int
    level: str
    message: str
    scene: str


@dataclass(frozen=True)
class ArtifactEvent:
    kind: ClassVar[str] = "artifact"
    seq: int
    time_unix_ms: int
    path: str
    size_bytes: int
    scene: str
    artifact_kind: str


@dataclass(frozen=True)
class UnknownEvent:
    """An event of a payload this client does not know (a newer daemon)."""

    kind: ClassVar[str] = "unknown"
    seq: int
    time_unix_ms: int


Event = Union[StateEvent, ProgressEvent, MetricRowEvent, LogEvent, ArtifactEvent, UnknownEvent]


def from_proto(ev: pb.SessionEvent) -> Event:
    which = ev.WhichOneof("payload")
    seq, t = int(ev.seq), int(ev.time_unix_ms)
    if which == "state":
        return StateEvent(seq, t, state_name(ev.state.state), ev.state.message)
    if which == "progress":
        p = ev.progress
        eta = p.eta_seconds if p.eta_seconds >= 0 and not math.isnan(p.eta_seconds) else None
        return ProgressEvent(seq, t, p.scene, p.stage, int(p.done), int(p.total), eta)
    if which == "metric_row":
        m = ev.metric_row
        return MetricRowEvent(
            seq, t, m.scene, m.table, m.frame, int(m.frame_index), tuple(m.columns), tuple(m.values)
        )
    if which == "log":
        return LogEvent(seq, t, ev.log.level, ev.log.message, ev.log.scene)
    if which == "artifact":
        a = ev.artifact
        return ArtifactEvent(seq, t, a.path, int(a.size_bytes), a.scene, a.kind)
    return UnknownEvent(seq, t)
