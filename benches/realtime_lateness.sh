#!/bin/sh
# Lateness of the demo graph's 1 kHz components in real time, with a CPU hog on every core, without
# and with --realtime (SCHED_FIFO, pinned, memory locked, sleeping waits). Needs root (or
# CAP_SYS_NICE + CAP_IPC_LOCK) for the second run. Prints the 1 kHz rows of each run's summary
# (late p50 / p99 / max, overruns).
#
#   cargo build --release && sh benches/realtime_lateness.sh [SECONDS]
set -eu
secs="${1:-60}"
bin="${CARGO_TARGET_DIR:-target}/release/myoflow"
cpus=$(nproc)
hogs=""
for _ in $(seq "$cpus"); do
    sh -c 'while :; do :; done' &
    hogs="$hogs $!"
done
trap 'kill $hogs 2>/dev/null || true' EXIT
for mode in plain realtime; do
    extra=""
    [ "$mode" = realtime ] && extra="--realtime 50"
    echo "== $mode ($secs s, $cpus busy-loop hogs)"
    # shellcheck disable=SC2086
    "$bin" run graphs/demo.toml --clock wall --duration "$secs s" --max-overruns 100 --max-lateness "1 h" $extra \
        | grep -E "^component|1 kHz" || true
done
