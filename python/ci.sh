#!/usr/bin/env bash
# The Python half of CI, run by .ci/run on a clean clone with only the Rust toolchain and a CPython 3
# (with its shared libpython) on PATH: makes the virtual environment target/pyenv, installs what
# python/requirements-ci.txt pins and the `myoflow` package (`pip install ./python`), then, with that
# environment active (so the embedded interpreter uses it: VIRTUAL_ENV) and linked (PYO3_PYTHON),
# runs the Rust tests of `python.component`, builds `myoflow --features python` and runs the package's
# pytest suite against it (a running graph and a recording).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
venv="$root/target/pyenv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r python/requirements-ci.txt
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check ./python
# shellcheck disable=SC1091
source "$venv/bin/activate"
export PYO3_PYTHON="$venv/bin/python"
cargo test -p myoflow-components-python --features python
cargo test --features python --test python_component -- --nocapture
cargo build --features python --bin myoflow
export MYOFLOW_BIN="${CARGO_TARGET_DIR:-$root/target}/debug/myoflow"
"$MYOFLOW_BIN" check graphs/python_component.toml
python -m pytest python/tests -q
