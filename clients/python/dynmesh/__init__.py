"""dynmesh: Python client of the dynmesh daemon (``dynmeshd``).

    from dynmesh import Client
    client = Client("127.0.0.1:50051")          # or Client(): $DYNMESH_ADDR
    session = client.run_pipeline(path_str="Mesh_models", metrics="all")
    session.wait()
    df = session.result_table("Basic_Geometry")

    exp = client.create_experiment(path="experiment.yaml")   # a virtual-lab experiment
    exp.wait()
    from dynmesh.lab import load_trajectory
    frames = load_trajectory(exp.experiment_dir)
"""

from .client import DEFAULT_ADDR, Client, Session, build_config
from .errors import DynmeshError, SessionFailedError
from .events import (
    FINAL_STATES,
    ArtifactEvent,
    Event,
    LogEvent,
    MetricRowEvent,
    ProgressEvent,
    StateEvent,
    UnknownEvent,
)
from .tables import parse_csv, parse_csv_records

__version__ = "0.1.0"


def __getattr__(name: str):
    # dynmesh.lab needs numpy: imported on first use only
    if name == "lab":
        import importlib

        return importlib.import_module(".lab", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "DEFAULT_ADDR",
    "FINAL_STATES",
    "ArtifactEvent",
    "Client",
    "DynmeshError",
    "Event",
    "LogEvent",
    "MetricRowEvent",
    "ProgressEvent",
    "Session",
    "SessionFailedError",
    "StateEvent",
    "UnknownEvent",
    "build_config",
    "parse_csv",
    "parse_csv_records",
]
