"""myoflow's side of `python.component`, run in the embedded interpreter: it picks up the user's
virtual environment, loads the user's class, reads its ports and builds its instance, and formats
Python errors as tracebacks without its own frames. Rust calls these functions; nothing here runs per
tick."""

import importlib.util
import inspect
import itertools
import json
import os
import sys
import traceback
import types


class PortsError(Exception):
    """A class's `ports` that myoflow cannot read; the message says what to change."""


def use_virtual_env():
    """Puts the site-packages of $VIRTUAL_ENV (set by `source ENV/bin/activate`) ahead of the
    interpreter's own, as running ENV/bin/python would. Returns the environment's folder, or None."""
    sys.argv = sys.argv or ["myoflow"]
    venv = os.environ.get("VIRTUAL_ENV")
    if not venv:
        return None
    cfg = os.path.join(venv, "pyvenv.cfg")
    if not os.path.isfile(cfg):
        raise RuntimeError(f"VIRTUAL_ENV={venv} is not a virtual environment (it has no pyvenv.cfg)")
    made_with = None
    with open(cfg, encoding="utf-8") as f:
        for line in f:
            key, _, value = line.partition("=")
            if key.strip() in ("version", "version_info"):
                made_with = value.strip()
    here = f"{sys.version_info.major}.{sys.version_info.minor}"
    if made_with and made_with != here and not made_with.startswith(here + "."):
        raise RuntimeError(
            f"the virtual environment VIRTUAL_ENV={venv} was made with Python {made_with}, but this "
            f"myoflow embeds Python {sys.version.split()[0]} ({sys.base_prefix}): make the environment "
            f"with that Python, or rebuild myoflow with PYO3_PYTHON={venv}/bin/python"
        )
    import site
    import sysconfig

    paths = {"base": venv, "platbase": venv}
    before = list(sys.path)
    for folder in dict.fromkeys(sysconfig.get_path(k, "venv", paths) for k in ("purelib", "platlib")):
        site.addsitedir(folder)
    added = [p for p in sys.path if p not in before]
    sys.path[:] = added + before
    sys.prefix = sys.exec_prefix = venv
    return venv


def require_numpy():
    """Imports numpy, or says where the embedded interpreter looked for it."""
    try:
        import numpy  # noqa: F401
    except ImportError as e:
        venv = os.environ.get("VIRTUAL_ENV")
        where = f"the virtual environment VIRTUAL_ENV={venv}" if venv else (
            f"the interpreter {sys.base_prefix} (no VIRTUAL_ENV is set: activate the environment "
            "that has your packages)")
        raise ImportError(f"python.component needs numpy, which {where} does not have: {e}") from None


_loads = itertools.count(1)


def load_class(path, class_name, module_name):
    """Runs the file as module `module_name` (`_2`, `_3` … added when a module of that name is
    loaded already; its folder importable, for its siblings) and returns `(class, [])`, or
    `(None, classes the file defines)` when it has no class of that name."""
    while module_name in sys.modules:
        module_name = f"{module_name.rsplit('__', 1)[0]}__{next(_loads)}"
    folder = os.path.dirname(os.path.abspath(path))
    if folder not in sys.path:
        sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    cls = getattr(module, class_name, None)
    if inspect.isclass(cls):
        return cls, []
    defined = sorted(
        name for name, value in vars(module).items()
        if inspect.isclass(value) and value.__module__ == module_name
    )
    return None, defined


def where(obj):
    """`(file, first line)` of a function or class, as well as inspect can tell."""
    obj = getattr(obj, "__func__", obj)
    try:
        return inspect.getsourcefile(obj) or "?", inspect.getsourcelines(obj)[1]
    except (OSError, TypeError):
        return "?", 0


def declare(cls, params_json, rate_hz):
    """The class's ports as JSON, `{"inputs": [[name, spec]...], "outputs": [...]}` with every spec a
    dict, and where they are declared. `ports` is a dict, or a function of (params, rate_hz)
    returning one: `{"inputs": {"emg": 8}, "outputs": {"env": {"width": 8, "unit": "V"}}}`."""
    ports = getattr(cls, "ports", None)
    file, line = where(ports if callable(ports) else cls)
    if ports is None:
        raise PortsError(
            "is missing: give the class `ports`, a dict or a staticmethod (params, rate_hz) -> dict "
            "like {'inputs': {'emg': 8}, 'outputs': {'env': 8}}")
    spec = ports(json.loads(params_json), rate_hz) if callable(ports) else ports
    if not isinstance(spec, dict):
        raise PortsError(f"must be (or return) a dict, not {type(spec).__name__}")
    unknown = sorted(set(spec) - {"inputs", "outputs"})
    if unknown:
        raise PortsError(f"has key {unknown[0]!r}; its keys are 'inputs' and 'outputs'")
    out = {}
    for role in ("inputs", "outputs"):
        table = spec.get(role, {})
        if not isinstance(table, dict):
            raise PortsError(f"{role!r} must be a dict of port name -> width or spec, not {type(table).__name__}")
        listed = []
        for name, port in table.items():
            if isinstance(port, int) and not isinstance(port, bool):
                port = {"width": port}
            if not isinstance(port, dict):
                raise PortsError(
                    f"{role[:-1]} {name!r} must be a width (int) or a dict like "
                    f"{{'width': 8, 'type': 'f64'}}, not {type(port).__name__}")
            listed.append([str(name), port])
        out[role] = listed
    return json.dumps(out), file, line


def make(cls, params_json, rate_hz, inputs, outputs):
    """The instance, `cls(params, rate_hz)`, and its bound step, start and stop (None when absent),
    with the port arrays wrapped in read-only mappings (the arrays stay the same every tick)."""
    instance = cls(json.loads(params_json), rate_hz)
    step = getattr(instance, "step", None)
    if not callable(step):
        raise PortsError("has no `step(self, t, inputs, outputs)` method")
    for array in inputs.values():
        array.setflags(write=False)
    hooks = [getattr(instance, name, None) for name in ("start", "stop")]
    hooks = [h if callable(h) else None for h in hooks]
    return (instance, step, *hooks, types.MappingProxyType(inputs), types.MappingProxyType(outputs))


def format_error(error, tb=None):
    """The traceback of `error` (or `tb`, the one Rust kept beside it), without this file's frames."""
    if tb is not None:
        error = error.with_traceback(tb)
    te = traceback.TracebackException.from_exception(error)
    te.stack = traceback.StackSummary.from_list(
        [frame for frame in te.stack if frame.filename != __file__])
    return "".join(te.format()).rstrip()
