"""`topics` and `subscribe` against a running graph: a one-host graph run with `--host` (so it
publishes on zenoh, listening on a loopback port), a 200 Hz ramp (value = graph time) and a Python
component doubling it."""

import subprocess
import time

import numpy as np
import pytest

import myoflow
from conftest import REPO, free_port

GRAPH = """
[graph]
name = "pylive"
duration = "{duration}"

[hosts.lab]
listen = ["tcp/127.0.0.1:{port}"]

[components.ramp]
kind = "source.signal"
rate = "200 Hz"
host = "lab"
params = {{ waveform = "ramp", slope = 1.0, channels = 2 }}

[components.double]
kind = "python.component"
rate = "200 Hz"
host = "lab"
params = {{ file = "double.py", class = "Double" }}
inputs.x = "ramp.out"
"""

DOUBLE = """
class Double:
    ports = {"inputs": {"x": 2}, "outputs": {"y": {"channels": ["a", "b"], "unit": "s"}}}
    def __init__(self, params, rate_hz):
        pass
    def step(self, t, inputs, outputs):
        outputs["y"][:] = 2 * inputs["x"]
"""


@pytest.fixture()
def running(myoflow_bin, tmp_path):
    port = free_port()
    (tmp_path / "double.py").write_text(DOUBLE)
    graph = tmp_path / "pylive.toml"
    graph.write_text(GRAPH.format(duration="20 s", port=port))
    proc = subprocess.Popen([myoflow_bin, "run", str(graph), "--host", "lab", "--clock", "wall"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield f"tcp/127.0.0.1:{port}", proc
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _topics(endpoint, proc):
    """The graph's topics, asked until its host answers (it is starting)."""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"myoflow exited {proc.returncode}:\n{proc.stderr.read()}")
        listed = myoflow.topics("pylive", connect=[endpoint], wait=2.0)
        if listed:
            return listed
    pytest.fail("the running host never answered its topics")


def test_topics_lists_what_the_running_host_publishes(running):
    endpoint, proc = running
    listed = _topics(endpoint, proc)
    assert [(t["key"], t["type"], t["rate_hz"], t["host"]) for t in listed] == [
        ("myoflow/pylive/double/y", "f64[2]", 200.0, "lab"),
        ("myoflow/pylive/ramp/out", "f64[2]", 200.0, "lab"),
    ]


def test_subscribe_yields_numpy_samples_with_their_stamps(running):
    endpoint, proc = running
    _topics(endpoint, proc)  # the host is up
    with myoflow.subscribe("myoflow/pylive/double/y", connect=[endpoint], timeout=20) as sub:
        t, values = sub.take(40)
    assert values.shape == (40, 2), f"{len(t)} samples; errors {sub.errors}"
    assert sub.errors == []
    # Stamps on the 200 Hz grid, in order, none missing while subscribed.
    ticks = np.rint(t * 200).astype(int)
    assert np.allclose(t * 200, ticks, atol=1e-6)
    assert np.array_equal(np.diff(ticks), np.ones(39, dtype=int))
    # Every sample is the Python component's: twice a ramp sample (value = its graph time), the
    # same on both channels. On its own thread in wall clock it reads the newest ramp sample the
    # main thread has published by its tick: this tick's or an earlier one, never a later one.
    assert np.array_equal(values[:, 0], values[:, 1])
    ramp_ticks = values[:, 0] / 2 * 200
    assert np.allclose(ramp_ticks, np.rint(ramp_ticks), atol=1e-6)
    assert np.all(np.rint(ramp_ticks) <= ticks)
    assert np.all(np.diff(ramp_ticks) >= 0)


def test_a_key_expression_subscribes_to_every_topic_of_the_graph(running):
    endpoint, proc = running
    _topics(endpoint, proc)
    with myoflow.subscribe("myoflow/pylive/**", connect=[endpoint], timeout=20) as sub:
        keys = set()
        for sample in sub:
            keys.add(sample.key)
            assert isinstance(sample.values, np.ndarray) and sample.values.shape == (2,)
            if len(keys) == 2:
                break
    assert keys == {"myoflow/pylive/double/y", "myoflow/pylive/ramp/out"}
