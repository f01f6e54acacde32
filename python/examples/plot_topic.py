"""Plots a live myoflow topic with matplotlib: the last few seconds of every channel, redrawn as
samples arrive.

    pip install './python[plot]'
    cargo run --release -- run graphs/emg_teleop_two_host.toml --host robot &
    cargo run --release -- run graphs/emg_teleop_two_host.toml --host acquisition &
    python python/examples/plot_topic.py myoflow/emg_teleop_two_host/subject/emg -e tcp/127.0.0.1:7447

`myoflow topics -e ENDPOINT` (or `myoflow.topics(connect=[ENDPOINT])`) lists the keys.
"""

import argparse
import collections
import threading

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation

import myoflow


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("key", help="myoflow/<graph>/<component>/<port>")
    ap.add_argument("-e", "--connect", action="append", default=[], help="zenoh endpoint of a host")
    ap.add_argument("--seconds", type=float, default=5.0, help="how much history to show")
    args = ap.parse_args()

    info = {t["key"]: t for t in myoflow.topics(connect=args.connect)}.get(args.key)
    rate_hz = info["rate_hz"] if info else 1000.0
    history = collections.deque(maxlen=int(args.seconds * rate_hz))
    lock = threading.Lock()
    sub = myoflow.subscribe(args.key, connect=args.connect)

    def receive():
        for sample in sub:
            with lock:
                history.append((sample.t, sample.values))

    threading.Thread(target=receive, daemon=True).start()

    fig, ax = plt.subplots()
    ax.set_xlabel("graph time (s)")
    ax.set_title(args.key + (f"  ({info['type']}, {rate_hz:g} Hz)" if info else ""))
    lines = []

    def update(_frame):
        with lock:
            if not history:
                return lines
            t = np.array([s[0] for s in history])
            y = np.array([s[1] for s in history], dtype=float)
        if not lines:
            lines.extend(ax.plot(t, y))
            ax.legend([f"[{i}]" for i in range(y.shape[1])], loc="upper left", ncol=4)
        for i, line in enumerate(lines):
            line.set_data(t, y[:, i])
        ax.set_xlim(t[0], max(t[-1], t[0] + 1e-3))
        lo, hi = float(y.min()), float(y.max())
        pad = 0.05 * (hi - lo or 1.0)
        ax.set_ylim(lo - pad, hi + pad)
        return lines

    animation = FuncAnimation(fig, update, interval=50, cache_frame_data=False)
    try:
        plt.show()
    finally:
        del animation
        sub.close()


if __name__ == "__main__":
    main()
