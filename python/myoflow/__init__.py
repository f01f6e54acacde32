"""myoflow from Python: live topics of a running graph (`subscribe`, `topics`) and MCAP recordings
(`read_mcap`), as numpy arrays with their graph-time stamps."""

from .wire import Frame, WireError, decode
from .live import Sample, Subscription, subscribe, topics
from .recording import Channel, read_mcap

__all__ = [
    "Channel",
    "Frame",
    "Sample",
    "Subscription",
    "WireError",
    "decode",
    "read_mcap",
    "subscribe",
    "topics",
]
