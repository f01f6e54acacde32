"""`read_mcap` on a real recording: graphs/python_component.toml (the README's Python graph, a Python
component beside filter.butterworth) run by `myoflow run --record`, read back with names, units, rates
and exact values."""

import numpy as np
import pytest

import myoflow
from conftest import REPO, run



@pytest.fixture(scope="module")
def recording(myoflow_bin, tmp_path_factory):
    out = REPO / "out" / "python_test"
    out.mkdir(parents=True, exist_ok=True)
    path = out / "python_component.mcap"
    path.unlink(missing_ok=True)
    run(myoflow_bin, "run", "graphs/python_component.toml", "--out", out, "--record", path,
        "--record-only", "myo,envelope,envelope_py")
    return myoflow.read_mcap(path)


def test_every_recorded_port_is_read_with_its_description(recording):
    assert list(recording) == ["/myo/emg", "/envelope/out", "/envelope_py/out"]
    py = recording["/envelope_py/out"]
    assert (py.component, py.kind, py.port, py.elem, py.width, py.rate_hz) == (
        "envelope_py", "python.component", "out", "f64", 8, 200.0)
    # Declared by the Python class's ports; the replayed EMG names none.
    assert (py.unit, py.names) == ("counts", [f"ch{i}" for i in range(1, 9)])
    assert recording["/myo/emg"].names == []


def test_samples_come_with_their_stamps_in_order(recording):
    emg = recording["/myo/emg"]
    assert emg.values.shape == (500, 8)
    assert emg.stamp_ns.tolist() == [k * 5_000_000 for k in range(500)]
    assert np.allclose(emg.t, np.arange(500) / 200.0)
    # The replayed rows are the file's, exactly.
    rows = np.loadtxt(REPO / "graphs/data/libemg-myo/emg_data_myo.csv", delimiter=",")
    assert np.array_equal(emg.values, rows[:500])


def test_the_recorded_python_envelope_is_the_rust_one_to_1e_12(recording):
    rust, py = recording["/envelope/out"], recording["/envelope_py/out"]
    assert np.array_equal(rust.stamp_ns, py.stamp_ns)
    assert np.abs(rust.values).max() > 1.0
    assert np.abs(rust.values - py.values).max() <= 1e-12


def test_a_channel_becomes_a_dataframe_indexed_by_time(recording):
    import pandas  # noqa: F401  (a test dependency: fails, not skips, when missing)

    frame = recording["/envelope_py/out"].to_pandas()
    assert list(frame.columns) == [f"ch{i}" for i in range(1, 9)]
    assert frame.index.name == "t_s" and frame.index[1] == 0.005
    assert frame.attrs == {"topic": "/envelope_py/out", "unit": "counts", "rate_hz": 200.0}
    assert np.array_equal(frame.to_numpy(), recording["/envelope_py/out"].values)
    unnamed = recording["/myo/emg"].to_pandas()
    assert list(unnamed.columns) == [f"emg[{i}]" for i in range(8)]


def test_only_the_topics_asked_for_are_read(recording, myoflow_bin):
    path = REPO / "out" / "python_test" / "python_component.mcap"
    assert list(myoflow.read_mcap(path, topics=["/envelope/out"])) == ["/envelope/out"]
