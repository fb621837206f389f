"""The servo-axis SSPs (ServoAxis.ssp, ServoAxisSpeedCoupled.ssp) run unchanged by three
engines: libcosim (the Open Simulation Platform's library, through libcosimpy), fmpy's
simulate_ssp and the repository's master. Answers from outside the code under test: each
engine's own SSP loader and initialization, and libcosim's integer-nanosecond clock against
the accumulated t += h of the other two.

What makes an archive portable, each checked here: no system connector (the set point is the
controller's move list), the values bound on each component (libcosim reads no system-level
binding), and every connected input starting at what its source outputs at the start time
(fmpy copies nothing during the initialization and starts every connection at 0; libcosim
and the master propagate)."""

import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu-pack"))

from cosim import engines, ssp  # noqa: E402
from cosim import servo_axis as SA  # noqa: E402

try:
    import libcosimpy  # noqa: F401
except ImportError:  # a failure, not a skip: the portability is what this file checks
    pytest.fail("libcosimpy is not installed: .venv/bin/pip install -r tests/requirements.txt",
                pytrace=False)

STOP, H = 0.15, 1e-4  # the load ramp, the hold, the first 50 ms of the move (it starts at 0.1 s)
ARCHIVES = {"torque": "ServoAxis", "speed": "ServoAxisSpeedCoupled"}


@pytest.fixture(scope="module")
def runs(fmus, tmp_path_factory):
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    d = tmp_path_factory.mktemp("ssp-engines")
    out = {}
    for cau, name in ARCHIVES.items():
        desc = SA.servo_axis(fmus, cau, position_source=1, screw_model=0)
        path = ssp.write_ssp(desc, d / f"{name}.ssp")
        lc, lc_bound = engines.run_libcosim(path, STOP, H)
        ms, ms_init = engines.run_master(path, STOP, H)
        out[cau] = {"desc": desc, "path": path, "libcosim": lc, "libcosim_bound": lc_bound,
                    "fmpy": engines.run_fmpy(path, STOP, H),
                    "fmpy_init": engines.fmpy_initial(path, STOP),
                    "master": ms, "master_init": ms_init}
    return out


@pytest.mark.xdist_group("ssp_engines")
@pytest.mark.parametrize("cau", list(ARCHIVES))
def test_the_archive_needs_nothing_from_outside(runs, cau):
    """Valid SSP 1.0; no system connector; every component's values in its own .ssv, bound on
    the component, each described; the move list in the controller's; no system-level
    binding."""
    from lxml import etree

    path = runs[cau]["path"]
    assert ssp.validate_ssp(path) == []
    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
        system = root.find("ssd:System", namespaces=ssp.NS)
        assert system.find("ssd:Connectors", namespaces=ssp.NS) is None
        assert system.find("ssd:ParameterBindings", namespaces=ssp.NS) is None
        for c in system.iterfind("ssd:Connections/ssd:Connection", namespaces=ssp.NS):
            assert c.get("startElement") and c.get("endElement"), etree.tostring(c)
        for comp in system.iterfind("ssd:Elements/ssd:Component", namespaces=ssp.NS):
            name = comp.get("name")
            b = comp.find("ssd:ParameterBindings/ssd:ParameterBinding", namespaces=ssp.NS)
            params = runs[cau]["desc"].components[name].parameters
            assert (b is not None) == bool(params), name
            if b is None:
                continue
            assert b.get("source") == f"resources/{name}.ssv"
            ps = etree.fromstring(zf.read(b.get("source")))
            got = {p.get("name"): p.get("description")
                   for p in ps.iterfind("ssv:Parameters/ssv:Parameter", namespaces=ssp.NS)}
            assert set(got) == set(params), name
            assert all(got.values()), name
    ctrl = runs[cau]["desc"].components["controller"].parameters
    assert (ctrl["setpoint.moves"], ctrl["setpoint.time[1]"], ctrl["setpoint.position[1]"]) \
        == (1, SA.SETPOINT_TIME, SA.SETPOINT)


@pytest.mark.xdist_group("ssp_engines")
@pytest.mark.parametrize("cau", list(ARCHIVES))
def test_every_engine_applies_every_bound_value(runs, cau):
    """The archive's bound values (Real, Integer, Boolean), read back from libcosim, from fmpy's
    and from the master's components after their initialization: all of them, exactly. The
    connected inputs' start values equal what their sources output at the start time, in
    each engine (libcosim's and the master's after their propagating initialization, fmpy's
    as its components initialize alone): any importer starts from the same state."""
    r = runs[cau]
    bound = engines.bound_values(r["path"])
    desc = r["desc"]
    starts = {f"{c.dst}.{c.input}": f"{c.src}.{c.output}" for c in desc.connections}
    assert set(starts) <= set(bound)  # every connected input has its start in the archive
    assert len(bound) - len(starts) >= 8  # and the parameters: inertia, causality flags, moves
    lc0 = r["libcosim"][0]
    for name, value in bound.items():
        got_lc = lc0[name] if name in starts else r["libcosim_bound"][name]
        assert got_lc == value, f"libcosim {name}: {got_lc} against {value}"
        assert r["fmpy_init"][name] == value, f"fmpy {name}"
        assert r["master_init"][name] == value, f"master {name}"
        assert type(r["master_init"][name]) is type(value) or name in starts, name
    for dst, src in starts.items():
        assert lc0[dst] == lc0[src], f"libcosim at t = 0: {dst} {lc0[dst]} against {src} {lc0[src]}"
        assert r["fmpy_init"][src] == bound[dst], f"fmpy at t = 0: {src} against {dst}'s start"
        assert r["master_init"][src] == bound[dst], f"master at t = 0: {src}"
    # the bindings mattered: values the FMUs do not have by default
    assert bound["screw.drive.torqueDriven"] is (cau == "torque")
    assert bound["controller.feedback.positionSource"] == 1
    assert bound["screw.ramp.duration"] == 0.0


@pytest.mark.xdist_group("ssp_engines")
@pytest.mark.parametrize("cau", list(ARCHIVES))
def test_three_engines_give_the_same_run(runs, cau):
    """Every output connector, at every communication point to 0.15 s: libcosim (t = k h in
    integer nanoseconds) against the master (t += h in doubles) within 1e-3 of the signal's
    range over the run; fmpy's simulate_ssp against the master (the same clock, the same
    Jacobi; fmpy starts the connections at 0, the master propagates: the same values, since
    the inputs start consistent) within 1e-9. The run did what the scenario says: the load at
    20 kN, the move under way at the rated speed's order."""
    r = runs[cau]
    lc, fp, ms = r["libcosim"], r["fmpy"], r["master"]
    n = round(STOP / H) + 1
    assert len(lc) == len(fp) == len(ms) == n
    assert np.max(np.abs(lc["time"] - ms["time"])) < 1e-12  # the clocks differ by rounding only
    assert np.max(np.abs(lc["time"] - ms["time"])) > 0
    outs = [k for k, (kind, _) in engines.archive_connectors(r["path"]).items() if kind == "output"]
    assert set(outs) == set(ms.dtype.names[1:]) == set(fp.dtype.names[1:])
    assert len(outs) >= 20
    d_lc = engines.largest_differences(lc, ms, ms)
    d_fp = engines.largest_differences(fp, ms, ms, slice(1, None))
    assert set(d_lc) == set(d_fp) == set(outs)
    bad = {k: v for k, v in d_lc.items() if not v <= 1e-3}
    assert not bad, f"libcosim against the master, difference / range: {bad}"
    bad = {k: v for k, v in d_fp.items() if not v <= 1e-9}
    assert not bad, f"fmpy against the master, difference / range: {bad}"
    # the scenario ran: the load ramped to 20 kN, the move started at 0.1 s and is under way
    assert ms["load.force"][-1] == pytest.approx(-20e3)
    ref = ms["controller.positionReference"]
    t = ms["time"]
    assert np.all(ref[t < SA.SETPOINT_TIME - 1e-9] == ref[0])
    assert 2e-3 < ref[-1] < SA.SETPOINT
    x = "screw.load.position"
    assert 2e-3 < ms[x][-1] < SA.SETPOINT and lc[x][-1] == pytest.approx(ms[x][-1], abs=1e-9)


@pytest.mark.xdist_group("ssp_engines")
def test_an_archive_with_a_system_input_is_refused_by_libcosim(fmus, tmp_path):
    """Why the set point is not a system input: libcosim's loader refuses a connection that
    starts at a system connector (SSP 1.0 allows it), naming the missing startElement."""
    desc = SA.servo_axis(fmus, "torque", position_source=1, screw_model=0, moves=None)
    path = ssp.write_ssp(desc, tmp_path / "WithInput.ssp")
    assert ssp.validate_ssp(path) == []
    with pytest.raises(RuntimeError, match="startElement"):
        engines.run_libcosim(path, 10 * H, H)
