"""One SSP archive run unchanged by three engines: libcosim (the Open Simulation Platform's
co-simulation library, through the `libcosimpy` package), fmpy's `simulate_ssp` and the
project's master (`cosim.master`), on one grid of communication points, with the values each
engine holds after its own initialization.

- `run_libcosim`: `CosimExecution.from_ssp_file` (libcosim's SSP loader: the components, their
  ParameterBindings, the connections), fixed step in integer nanoseconds, a time-series
  observer on every output connector and a last-value observer for the bound values.
- `run_fmpy`: `fmpy.ssp.simulation.simulate_ssp` with the archive's values as its
  `parameter_set` (fmpy applies no ParameterBinding itself); `fmpy_initial` instantiates and
  initializes the components the way simulate_ssp does and reads them back.
- `run_master`: the archive read back (`ssp.read_ssp`) and run by the master's Jacobi, with
  the initialization given ("propagate" or "zero").

Every result is a numpy structured array: `time` and one field per output connector
"component.connector", row k the values after k communication steps (row 0: after the
initialization; fmpy records none, so its row 0 is NaN). The clocks differ: libcosim counts
integer nanoseconds (t = k h exactly), fmpy and the master accumulate t += h in doubles.
"""

from __future__ import annotations

import shutil
import tempfile
from ctypes import POINTER, c_double, c_int, c_int64, c_size_t, c_uint32

import numpy as np

from . import ssp
from .system import build_master


def archive_connectors(path):
    """{"component.connector": (kind, type)} of every component connector of the archive."""
    import zipfile

    from lxml import etree

    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    out = {}
    for el in root.iterfind("ssd:System/ssd:Elements/ssd:Component", namespaces=ssp.NS):
        for c in el.iterfind("ssd:Connectors/ssd:Connector", namespaces=ssp.NS):
            typ = etree.QName(c[0]).localname
            out[f"{el.get('name')}.{c.get('name')}"] = (c.get("kind"), typ)
    return out


def bound_values(path):
    """{"component.variable": value} of every value the archive binds (its .ssv files)."""
    return ssp.read_ssp(path, unzip_dir=tempfile.mkdtemp(prefix="cosim-ssp-bound-")).parameter_values()


def _outputs(path):
    return [k for k, (kind, _) in archive_connectors(path).items() if kind == "output"]


def _steps(stop_time, step_size):
    n = round(stop_time / step_size)
    if n < 1 or abs(n * step_size - stop_time) > 1e-9 * stop_time:
        raise ValueError(f"stop time {stop_time} s is not a whole number of steps of {step_size} s")
    return n


# ---- libcosim ------------------------------------------------------------------------------
def _libcosim_error(what):
    from libcosimpy._internal import get_last_error_message

    return RuntimeError(f"libcosim: {what}: {get_last_error_message()}")


def _samples(observer, slave, vr, typ, n):
    """Samples 0 .. n - 1 of a Real or Integer variable of a time-series observer (libcosim's
    C call: libcosimpy 0.0.6's wrapper drops one sample when step 0 is among them)."""
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy._internal import libcosimc, wrap_function

    ct = {"Real": c_double, "Integer": c_int}[typ]
    get = wrap_function(lib=libcosimc(), funcname=f"cosim_observer_slave_get_{typ.lower()}_samples",
                        argtypes=[POINTER(CosimObserver), c_int, c_uint32, c_int64, c_size_t,
                                  ct * n, c_int64 * n, c_int64 * n], restype=c_int64)
    values, steps, times = (ct * n)(), (c_int64 * n)(), (c_int64 * n)()
    k = get(observer.ptr(), slave, vr, 0, n, values, steps, times)
    if k != n or list(steps[:k]) != list(range(n)):
        raise _libcosim_error(f"time series of slave {slave} variable {vr}: {k} samples of {n}")
    return np.array(values[:k], dtype=float), np.array(times[:k], dtype=np.int64)


def run_libcosim(path, stop_time, step_size):
    """The archive in libcosim, fixed step (integer nanoseconds), to stop_time. Returns
    (result, bound): `bound` the archive's bound values read back from libcosim (last-value
    observer, after the initialization and the first step: fixed parameters and the inputs'
    start values as the initialization left them are not in it, so the inputs are read from
    the result's row 0 instead)."""
    from libcosimpy.CosimEnums import CosimVariableType as T
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # libcosim's default level logs every FMI Library call (thousands of lines per load)
    log_output_level(CosimLogLevel.WARNING)
    n = _steps(stop_time, step_size)
    try:
        ex = CosimExecution.from_ssp_file(str(path), step_size=round(step_size * 1e9))
    except AssertionError:
        raise _libcosim_error(f"cannot load {path}") from None
    slaves = {}
    for info in ex.slave_infos():
        slaves[info.name.decode()] = (info.index, {v.name.decode(): v for v in ex.slave_variables(info.index)})
    series = CosimObserver.create_time_series(n + 2)
    last = CosimObserver.create_last_value()
    ex.add_observer(series)
    ex.add_observer(last)
    conns = archive_connectors(path)
    watched = []
    for name, (kind, typ) in conns.items():
        comp, var = name.split(".", 1)
        idx, vars_ = slaves[comp]
        if typ not in ("Real", "Integer"):
            raise ValueError(f"{name}: only Real and Integer connectors are observed, not {typ}")
        if not series.start_time_series(idx, vars_[var].reference, T[typ.upper()]):
            raise _libcosim_error(f"observing {name}")
        watched.append((name, idx, vars_[var].reference, typ))
    if not ex.step(1):
        raise _libcosim_error("initialization and first step")
    bound = {}
    for name, value in bound_values(path).items():
        comp, var = name.split(".", 1)
        if f"{comp}.{var}" in conns:
            continue  # a connected input's start: in row 0 of the result
        idx, vars_ = slaves[comp]
        v = vars_[var]
        read = {T.REAL.value: last.last_real_values, T.INTEGER.value: last.last_integer_values,
                T.BOOLEAN.value: last.last_boolean_values}[T(v.type).value]
        bound[name] = read(idx, [v.reference])[0]
    if n > 1 and not ex.step(n - 1):
        raise _libcosim_error(f"steps to {stop_time} s")
    cols, times = {}, None
    for name, idx, vr, typ in watched:
        cols[name], times = _samples(series, idx, vr, typ, n + 1)
    if list(times) != [k * round(step_size * 1e9) for k in range(n + 1)]:
        raise RuntimeError("libcosim's samples are not on the k h grid")
    return _array(times / 1e9, cols), bound


def _array(time, cols):
    dt = [("time", np.float64)] + [(k, np.float64) for k in cols]
    out = np.zeros(len(time), dtype=dt)
    out["time"] = time
    for k, v in cols.items():
        out[k] = v
    return out


# ---- fmpy ----------------------------------------------------------------------------------
def run_fmpy(path, stop_time, step_size):
    """The archive in fmpy's simulate_ssp (Jacobi; every connection starts at 0 for the first
    step, the components' own initialization from the archive's values), re-indexed so that
    row k holds the values after k steps (fmpy names row k - 1 by the step's start time)."""
    from fmpy.ssp.simulation import simulate_ssp

    n = _steps(stop_time, step_size)
    a = simulate_ssp(str(path), stop_time=stop_time, step_size=step_size,
                     parameter_set=ssp.fmpy_parameter_set(path))
    if len(a) < n:
        raise RuntimeError(f"fmpy: {len(a)} steps of {n}")
    cols = {k: np.concatenate([[np.nan], a[k][:n].astype(float)]) for k in _outputs(path)}
    t = np.concatenate([[a["time"][0]], a["time"][:n] + step_size])
    return _array(t, cols)


def fmpy_initial(path, stop_time=None):
    """{"component.variable": value} after fmpy's initialization of each component
    (`fmpy.ssp.simulation.instantiate_fmu` with the archive's values, as simulate_ssp does):
    every bound value and every output connector."""
    from fmpy import extract
    from fmpy.ssp.simulation import add_path, find_components, free_fmu, get_value, instantiate_fmu
    from fmpy.ssp.ssd import read_ssd

    sd = read_ssd(str(path))
    add_path(sd.system)
    comps = find_components(sd.system)
    unzip = extract(str(path))
    ps = ssp.fmpy_parameter_set(path)
    names = list(bound_values(path)) + _outputs(path)
    out = {}
    done = []
    try:
        for c in comps:
            instantiate_fmu(c, unzip, 0.0, stop_time, ps)
            done.append(c)
        by_name = {c.name: c for c in comps}
        for name in names:
            comp, var = name.split(".", 1)
            out[name] = get_value(by_name[comp], var)
    finally:
        for c in done:
            free_fmu(c)
        shutil.rmtree(unzip, ignore_errors=True)
    return out


# ---- the master ----------------------------------------------------------------------------
def run_master(path, stop_time, step_size, initial_inputs="propagate"):
    """The archive read back and run by the master's Jacobi. Returns (result, initial): the
    bound values and the output connectors read from the components after the
    initialization."""
    desc = ssp.read_ssp(path)
    m = build_master(desc)
    try:
        m.initialize(desc.start_time, initial_inputs=initial_inputs)
        initial = {}
        for name in list(desc.parameter_values()) + _outputs(path):
            comp, var = name.split(".", 1)
            initial[name] = m.components[comp].get1(var)
        r = m.run_fixed(stop_time, step_size)
    finally:
        m.close()
    outs = _outputs(path)
    return _array(r["time"], {k: r[k].astype(float) for k in outs}), initial


def largest_differences(a, b, ref, rows=slice(None)):
    """{connector: the largest |a - b| over `rows`, divided by the range of `ref` (the
    connector's max - min over the run; 1 where it is constant)} for the fields a and b share
    but time."""
    out = {}
    for k in a.dtype.names[1:]:
        if k not in b.dtype.names:
            continue
        span = float(np.ptp(ref[k][np.isfinite(ref[k])])) or 1.0
        out[k] = float(np.max(np.abs(a[k][rows] - b[k][rows]))) / span
    return out
