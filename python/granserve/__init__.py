"""granserve's Python client: see granserve.client."""

from granserve.client import ApiError, PhaseDiagram, Server, Session, Sweep

__all__ = ["ApiError", "PhaseDiagram", "Server", "Session", "Sweep"]
__version__ = "0.1.0"
