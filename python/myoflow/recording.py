"""MCAP recordings of `myoflow run GRAPH --record FILE.mcap` (README, "Recording and replaying a run"):
one channel per recorded output port, topic `/<component>/<port>`, JSON messages `{"values": [...]}`
stamped with graph time in ns, the port's description in the channel's metadata."""

import json
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np


@dataclass
class Channel:
    """One recorded port: its description and every sample, in stamp order."""

    topic: str
    component: str
    kind: str
    port: str
    elem: str  # "f64" or "bool"
    width: int
    rate_hz: float
    names: list  # one name per channel, or [] when the port names none
    unit: str
    doc: str
    stamp_ns: np.ndarray = field(repr=False)  # int64, shape (n,)
    values: np.ndarray = field(repr=False)  # float64 (bool for a bool port), shape (n, width)

    @property
    def t(self):
        """The stamps in seconds of graph time."""
        return self.stamp_ns * 1e-9

    @property
    def columns(self):
        """A name per channel: the port's own, else `port[i]`."""
        if len(self.names) == self.width:
            return list(self.names)
        return [f"{self.port}[{i}]" for i in range(self.width)]

    def to_pandas(self):
        """A DataFrame indexed by time in seconds (`t_s`), one column per channel, with the unit and
        the topic in `.attrs`."""
        import pandas as pd

        frame = pd.DataFrame(self.values, columns=self.columns,
                             index=pd.Index(self.t, name="t_s"))
        frame.attrs.update(topic=self.topic, unit=self.unit, rate_hz=self.rate_hz)
        return frame


def _rate_hz(text):
    """`rate` metadata, `num/den` Hz (`1000/1`)."""
    num, _, den = text.partition("/")
    return float(Fraction(int(num), int(den or 1)))


def _describe(topic, metadata):
    m = dict(metadata)
    missing = [k for k in ("component", "port", "elem", "width", "rate") if k not in m]
    if missing:
        raise ValueError(f"channel {topic} is not a myoflow port: its metadata lacks {missing}")
    return dict(topic=topic, component=m["component"], kind=m.get("kind", ""), port=m["port"],
                elem=m["elem"], width=int(m["width"]), rate_hz=_rate_hz(m["rate"]),
                names=json.loads(m.get("channels", "[]")), unit=m.get("unit", ""),
                doc=m.get("doc", ""))


def read_mcap(path, topics=None):
    """Every recorded port of the file (or those in `topics`, e.g. `["/subject/emg"]`) as
    `{topic: Channel}`, in the order the file lists them. A sample whose width is not its port's is
    refused, naming its topic and stamp."""
    from mcap.reader import make_reader

    wanted = set(topics) if topics is not None else None
    described, stamps, rows = {}, {}, {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for _, channel, message in reader.iter_messages(topics=topics, log_time_order=True):
            topic = channel.topic
            if topic not in described:
                described[topic] = _describe(topic, channel.metadata)
                stamps[topic], rows[topic] = [], []
            values = json.loads(message.data)["values"]
            if len(values) != described[topic]["width"]:
                raise ValueError(f"{path}: {topic} at {message.log_time} ns has {len(values)} values, "
                                 f"its port {described[topic]['width']}")
            stamps[topic].append(message.log_time)
            rows[topic].append(values)
        # Ports recorded without a single sample still appear, empty.
        summary = reader.get_summary()
        for channel in (summary.channels.values() if summary else []):
            if channel.topic not in described and (wanted is None or channel.topic in wanted):
                described[channel.topic] = _describe(channel.topic, channel.metadata)
                stamps[channel.topic], rows[channel.topic] = [], []
    out = {}
    for topic, d in described.items():
        dtype = bool if d["elem"] == "bool" else np.float64
        values = np.array(rows[topic], dtype=dtype).reshape(len(rows[topic]), d["width"])
        out[topic] = Channel(**d, stamp_ns=np.array(stamps[topic], dtype=np.int64), values=values)
    return out
