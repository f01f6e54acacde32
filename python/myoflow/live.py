"""A running graph's topics over zenoh: `subscribe` to one (or a key expression) as numpy arrays with
their stamps, `topics` to list what the running hosts publish. Topics are published by hosts of split
graphs (`myoflow run GRAPH --host NAME`) on `myoflow/<graph>/<component>/<port>`."""

import json
import queue
import time
from dataclasses import dataclass

import numpy as np

from .wire import decode

#: How long `subscribe` waits for a sample before `__next__` gives up, when no `timeout` is given.
FOREVER = None


@dataclass(frozen=True)
class Sample:
    """One sample of one topic."""

    key: str
    stamp_ns: int
    seq: int
    sent_ns: int
    values: np.ndarray

    @property
    def t(self):
        """The sample's graph time in seconds."""
        return self.stamp_ns * 1e-9


def _config(connect, listen, config):
    """A zenoh config for a tool, as `myoflow echo` makes it: explicit endpoints turn multicast
    scouting off, and a reader that only connects listens nowhere."""
    import zenoh

    conf = zenoh.Config.from_file(config) if config else zenoh.Config()
    connect, listen = list(connect or []), list(listen or [])
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(connect))
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    if not config:
        if connect or listen:
            conf.insert_json5("scouting/multicast/enabled", "false")
        if not listen:
            conf.insert_json5("listen/endpoints", "[]")
    return conf


def _open(connect, listen, config):
    import zenoh

    return zenoh.open(_config(connect, listen, config))


def _has_wildcard(key):
    return "*" in key or "$" in key


class Subscription:
    """The samples of `key` as they arrive: iterate it (each item a `Sample`), or `take(n)` a block.
    Iteration ends at the end of stream of a single topic (its host stopped), after `timeout` seconds
    without a sample (if given), or when closed. Use it as a context manager to close it."""

    def __init__(self, key, session, owns_session, timeout, capacity):
        self.key = key
        self.timeout = timeout
        self._session = session
        self._owns = owns_session
        self._queue = queue.Queue(maxsize=capacity)
        self.dropped = 0
        self.errors = []
        self._ended = False
        self._subscriber = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample):
        try:
            frame = decode(sample.payload.to_bytes())
        except ValueError as e:
            self.errors.append(f"{sample.key_expr}: {e}")
            return
        if frame.is_sample:
            item = Sample(str(sample.key_expr), frame.stamp_ns, frame.seq, frame.sent_ns, frame.values)
        elif frame.is_end:
            item = ("end", str(sample.key_expr))
        else:
            return
        try:
            self._queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def __iter__(self):
        return self

    def __next__(self):
        while not self._ended:
            try:
                item = self._queue.get(timeout=self.timeout)
            except queue.Empty:
                raise StopIteration from None
            if isinstance(item, Sample):
                return item
            if not _has_wildcard(self.key):
                self._ended = True
        raise StopIteration

    def take(self, n):
        """The next `n` samples (fewer if the stream ends or times out) as `(t, values)`: stamps in
        seconds, shape (k,), and values, shape (k, width)."""
        got = []
        for sample in self:
            got.append(sample)
            if len(got) == n:
                break
        t = np.array([s.t for s in got])
        values = np.array([s.values for s in got]) if got else np.empty((0, 0))
        return t, values

    def close(self):
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None
        if self._owns and self._session is not None:
            self._session.close()
            self._session = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def subscribe(key, *, connect=None, listen=None, config=None, session=None, timeout=FOREVER,
              capacity=100_000):
    """Subscribes to `key` (`myoflow/<graph>/<component>/<port>`, or a key expression such as
    `myoflow/teleop/**`). `connect`/`listen`: zenoh endpoints (a host's `listen` endpoint, e.g.
    `tcp/127.0.0.1:7447`); `config`: a zenoh JSON5 config file (TLS); `session`: an open zenoh session
    to use instead. Samples that arrive while `capacity` are waiting unread are dropped and counted
    in `.dropped`; payloads that do not decode are listed in `.errors`."""
    owns = session is None
    if owns:
        session = _open(connect, listen, config)
    return Subscription(key, session, owns, timeout, capacity)


def _wait_for_peers(session, wait_s):
    """Waits until the number of peers has not grown for 0.3 s (or `wait_s` passed)."""
    deadline = time.monotonic() + wait_s
    peers, since = 0, time.monotonic()
    while time.monotonic() < deadline:
        now = len(list(session.info.peers_zid())) + len(list(session.info.routers_zid()))
        if now != peers:
            peers, since = now, time.monotonic()
        elif peers > 0 and time.monotonic() - since > 0.3:
            break
        time.sleep(0.02)
    return max(deadline - time.monotonic(), 0.5)


def topics(graph=None, *, connect=None, listen=None, config=None, session=None, wait=2.0):
    """What the running hosts publish (of every graph, or of `graph`), as `myoflow topics` lists it: a
    list of dicts with `key`, `graph`, `host`, `component`, `port`, `type` (`f64[8]`) and `rate_hz`,
    sorted by key."""
    owns = session is None
    if owns:
        session = _open(connect, listen, config)
    try:
        left = _wait_for_peers(session, wait)
        found = {}
        for reply in session.get(f"myoflow/{graph or '*'}/@topics/*", timeout=left):
            if reply.ok is None:
                continue
            try:
                listed = json.loads(reply.ok.payload.to_bytes())
            except ValueError:
                continue
            for topic in listed:
                found.setdefault(topic["key"], topic)
        return [found[k] for k in sorted(found)]
    finally:
        if owns:
            session.close()
