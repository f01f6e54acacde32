"""A linear EMG envelope written in Python, for `python.component` (graphs/python_component.toml).

The same design as myoflow's `filter.butterworth`: scipy's digital Butterworth filter in second-order
sections, `scipy.signal.butter(order, cutoff_hz, btype, fs=rate, output="sos")`, applied causally one
sample per tick with `scipy.signal.sosfilt`, whose state (`zi`) is kept across steps, starting from rest
(zero state, like `sosfilt` without `zi`).

Params (the graph's `params.params`): `order`, `cutoff_hz`, `btype` ("low" or "high", default low),
`channels` (default 1), `unit` (of `in`, default none), `names` (one per channel, for recordings and
tools; default none).
"""

import numpy as np
from scipy import signal


class Envelope:
    @staticmethod
    def ports(params, rate_hz):
        n = int(params.get("channels", 1))
        out = {"width": n, "unit": params.get("unit", ""), "doc": "envelope, unit of `in`"}
        if "names" in params:
            out["channels"] = list(params["names"])
        return {"inputs": {"in": {"width": n, "doc": "rectified EMG"}}, "outputs": {"out": out}}

    def __init__(self, params, rate_hz):
        order, cutoff_hz = int(params["order"]), float(params["cutoff_hz"])
        if not 0.0 < cutoff_hz < rate_hz / 2:
            raise ValueError(f"cutoff_hz = {cutoff_hz} must lie between 0 and {rate_hz / 2} Hz (Nyquist)")
        channels = int(params.get("channels", 1))
        btype = params.get("btype", "low")
        self.sos = signal.butter(order, cutoff_hz, btype=btype, fs=rate_hz, output="sos")
        # sosfilt's state for a (samples, channels) block filtered along axis 0.
        self.zi = np.zeros((self.sos.shape[0], 2, channels))
        self.block = np.zeros((1, channels))

    def step(self, t, inputs, outputs):
        self.block[0] = inputs["in"]
        y, self.zi = signal.sosfilt(self.sos, self.block, axis=0, zi=self.zi)
        outputs["out"][:] = y[0]


class BlockEnvelope(Envelope):
    """The same filter, run slower than its input: every tick `step` gets the samples that arrived
    since the last one as a block (a window input) and filters them in one `sosfilt` call, the state
    kept across blocks, publishing the last filtered sample. So the output at a tick is the per-sample
    filter's value at the newest sample, with one Python call per block instead of one per sample.

    Params: those of `Envelope`, plus `input_rate_hz`, the rate of the samples (the filter is designed
    at that rate, not at the component's own).
    """

    @staticmethod
    def ports(params, rate_hz):
        ports = Envelope.ports(params, rate_hz)
        ports["inputs"]["in"]["window"] = True
        return ports

    def __init__(self, params, rate_hz):
        super().__init__(params, float(params["input_rate_hz"]))

    def step(self, t, inputs, outputs):
        block = inputs["in"]
        if len(block) == 0:
            return False  # no new sample: publish nothing
        y, self.zi = signal.sosfilt(self.sos, block, axis=0, zi=self.zi)
        outputs["out"][:] = y[-1]
