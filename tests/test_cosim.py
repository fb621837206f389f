"""The co-simulation master (fmu-pack/cosim), the SSP of the servo axis and the closed loop of
PositionController, ServoMotor, InvertedRollerScrew and LoadProfile, against answers worked
out apart from the code under test: the SSP 1.0 schemas and fmpy's own simulate_ssp, the
double-S move time by hand, the screw's transmission-error output, each FMU's own energy
integrals, a Richardson-extrapolated fine fixed-step reference, the linear stability analysis
and the brackets documented by fmu-pack/closed_loop.py."""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "fmu-pack"))

from cosim import linear, ssp, stability  # noqa: E402
from cosim import servo_axis as SA  # noqa: E402
from cosim.system import build_master  # noqa: E402

import closed_loop as CL  # noqa: E402

LIMITS = ROOT / "fmu-pack" / "doc" / "closed_loop_limits.json"


def run(desc, h, stop=None, signals=None, initial_inputs="propagate", record=()):
    m = build_master(desc, signals=signals or SA.signals(desc, initial_inputs), record=record)
    try:
        m.initialize(0.0, initial_inputs=initial_inputs)
        return m.run_fixed(stop or desc.stop_time, h)
    finally:
        m.close()


# ---- SSP -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ssp_files(fmus, tmp_path_factory):
    d = tmp_path_factory.mktemp("ssp")
    out = {}
    for cau, name in (("torque", "ServoAxis"), ("speed", "ServoAxisSpeedCoupled")):
        desc = SA.servo_axis(fmus, cau, position_source=1, screw_model=0)
        out[cau] = (desc, ssp.write_ssp(desc, d / f"{name}.ssp"))
    return out


@pytest.mark.xdist_group("cosim_ssp")
@pytest.mark.parametrize("cau", ["torque", "speed"])
def test_ssp_valid_and_read_back(ssp_files, cau):
    """Both SSPs validate against fmpy's SSP 1.0 XSDs (SystemStructure.ssd and the .ssv),
    fmpy's reader takes them, and reading one back gives the same system: components, FMU
    files (byte for byte), every parameter value exactly (type included), connections."""
    from fmpy.ssp.ssd import read_ssd

    desc, path = ssp_files[cau]
    assert ssp.validate_ssp(path) == []
    sd = read_ssd(path)
    assert {c.name for c in sd.system.elements} == set(desc.components)
    back = ssp.read_ssp(path)
    assert back.connections == desc.connections
    assert back.inputs.keys() == desc.inputs.keys()
    for name, spec in desc.components.items():
        got = back.components[name]
        assert Path(got.fmu).read_bytes() == Path(spec.fmu).read_bytes()
        assert got.parameters == spec.parameters
        for k, v in spec.parameters.items():
            assert type(got.parameters[k]) is type(v), k
    # the schema catches a broken file (the validation can fail)
    import zipfile

    bad = Path(path).with_name("broken.ssp")
    with zipfile.ZipFile(path) as zi, zipfile.ZipFile(bad, "w") as zo:
        for item in zi.namelist():
            data = zi.read(item)
            if item == "SystemStructure.ssd":
                data = data.replace(b'kind="input"', b'kind="sideways"', 1)
            zo.writestr(item, data)
    assert ssp.validate_ssp(bad)


@pytest.mark.xdist_group("cosim_ssp")
@pytest.mark.parametrize("cau", ["torque", "speed"])
def test_fmpy_simulate_ssp_equals_master_jacobi(ssp_files, cau):
    """fmpy.ssp.simulation.simulate_ssp (Jacobi, connectors starting at 0, the parameters of
    the file passed as its parameter_set) and the master's Jacobi with initial_inputs="zero"
    over the same file at the same step: every connector bit for bit (tolerance 0: both
    exchange the same doubles in the same order, so any difference is a scheme difference)."""
    _, path = ssp_files[cau]
    h, stop = 1e-4, 0.06
    desc = ssp.read_ssp(path)
    sig = SA.signals(desc, "zero")
    a = ssp.simulate_with_fmpy(path, stop, h, signals=sig)
    r = run(desc, h, stop, signals=sig, initial_inputs="zero")
    n = min(len(a), len(r) - 1)
    assert n >= 599
    names = [k for k in a.dtype.names[1:] if k in r.dtype.names]
    assert len(names) >= 20
    for k in names:
        np.testing.assert_array_equal(a[k][:n].astype(float), r[k][1:n + 1].astype(float), err_msg=k)
    # the runs did something: the load ramped to 20 kN * 0.06/0.05 -> held -20 kN
    assert a["load.force"][n - 1] == pytest.approx(-20e3)


# ---- the closed loop (roller-level screw) ----------------------------------------------------
@pytest.fixture(scope="module")
def roller_runs(fmus):
    out = {}
    for src in (1, 0):
        desc = SA.servo_axis(fmus, "torque", position_source=src, screw_model=1)
        out[src] = run(desc, 1e-4)
    return out


def double_s_time(h, v, a, j):
    """Biagiotti and Melchiorri eq. 3.30 case v and a reached: T = h / v + v / a + a / j."""
    assert v * v / a + v * a / j <= h and a * a / j <= v
    return h / v + v / a + a / j


@pytest.mark.xdist_group("cosim_roller")
def test_move_settles_with_linear_scale(roller_runs, fmus):
    """The 10 mm move against 20 kN at 90 mm/s: the reference ends at 0.1 s + the double-S
    time by hand (90 mm/s, 3 m/s2, 300 m/s3: 0.15111 s); by 30 ms later (five position-loop
    time constants 1 / Kv = 6.4 ms) the load is within 5 um of 10 mm and stays there, it never
    overshoots by more than 5 um, and it ends within 0.5 um (the linear scale sees the screw's
    deflection: no static error). The motor runs at the rated 1200 rpm (+-2 %) in the cruise."""
    r = roller_runs[1]
    t, x = r["time"], r["screw.load.position"]
    t_end = SA.SETPOINT_TIME + double_s_time(0.010, 0.09, 3.0, 300.0)
    assert t_end == pytest.approx(0.25111, abs=1e-5)
    late = t >= t_end + 0.030
    assert np.max(np.abs(x[late] - 0.010)) < 5e-6
    assert np.max(x) - 0.010 < 5e-6
    assert abs(x[-1] - 0.010) < 0.5e-6
    cruise = (t > 0.16) & (t < 0.2)
    assert np.all(np.abs(r["screw.drive.speed"][cruise] * 60 / (2 * math.pi) - 1200) < 24)
    # the reference reaches the target at the time by hand
    ref = r["controller.positionReference"]
    assert ref[np.searchsorted(t, t_end + 1e-3)] == pytest.approx(0.010, abs=1e-12)
    assert ref[np.searchsorted(t, t_end - 5e-3)] < 0.010 - 1e-7


@pytest.mark.xdist_group("cosim_roller")
def test_semi_closed_loop_error_is_the_transmission_error(roller_runs):
    """Motor encoder (semi-closed loop): the controller holds the motor angle at 10 mm / lead,
    so the load ends off by what the screw adds between the nut's angle and the load: its
    transmission error output (position - rigid position), about -44 um at 20 kN, to within
    0.2 um (the loop's remaining error at 0.5 s: nm). With the linear scale the static error
    vanishes (< 0.5 um) although the transmission error is the same."""
    enc, lin = roller_runs[0], roller_runs[1]
    err_enc = enc["screw.load.position"][-1] - 0.010
    te_enc = enc["screw.transmissionError"][-1]
    assert -60e-6 < te_enc < -30e-6
    assert err_enc == pytest.approx(te_enc, abs=0.2e-6)
    assert abs(lin["screw.load.position"][-1] - 0.010) < 0.5e-6
    assert lin["screw.transmissionError"][-1] == pytest.approx(te_enc, abs=1e-6)


@pytest.mark.xdist_group("cosim_roller")
def test_quasi_static_screw_comes_to_rest_after_the_move(roller_runs, fmus):
    """The same loop with the quasi-static roller level (screw dynamics.model 3): it takes the
    rollers during the move and hands them back to the dynamic equations as the drive stops.
    Handed back with the skew it held since it took them (-1.10e-4 rad against the -2.83e-5
    of its equilibrium there), the drive at rest drifted at a growing speed, -4e-4 to -1e-3
    rad/s from 275 to 500 ms, and the load ended 41 nm past the target; handed back at the
    skew's equilibrium it comes to rest like model 1's (2.4e-5 rad/s at 0.5 s). With the
    level's sliding sides sliding at the creep law's steady state from the dynamic velocity on,
    the load position ran up to 1.6 um from model 1's while the axis creeps before the move
    and the final transmission error 0.33 um from it; with them sticking (their creep
    anchored) up to 8 dynamic velocities, 0.32 um and 10 nm (physics.md, Quasi-static roller
    level)."""
    desc = SA.servo_axis(fmus, "torque", position_source=1, screw_model=3)
    r = run(desc, 1e-4)
    t, v, x = r["time"], r["screw.drive.speed"], r["screw.load.position"]
    # Model 1's drive still turns at 5.0e-4 rad/s at 0.4 s, 2.4e-5 at 0.5 s: model 3 comes to
    # rest with it (the drift it had grew from -4e-4 to -1e-3 rad/s over that time).
    late = t >= 0.4
    v1 = roller_runs[1]["screw.drive.speed"]
    assert np.max(np.abs(v[late] - v1[late])) < 1e-4
    assert abs(v[-1]) < 1e-4
    assert abs(x[-1] - 0.010) < 10e-9
    te3, te1 = r["screw.transmissionError"][-1], roller_runs[1]["screw.transmissionError"][-1]
    x1 = roller_runs[1]["screw.load.position"]
    gap = np.max(np.abs(x - x1))
    print(f"model 3 at rest: speed {v[-1]:+.2e} rad/s, load {x[-1] * 1e3:.7f} mm, TE "
          f"{te3 * 1e6:+.4f} um against model 1's {te1 * 1e6:+.4f} um; load position at "
          f"worst {gap * 1e9:.0f} nm from model 1's")
    assert abs(te3 - te1) < 30e-9
    assert gap < 0.5e-6


# ---- energy ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def energy_runs(fmus):
    desc = SA.servo_axis(fmus, "torque", position_source=1, screw_model=0)
    return {h: CL.energy_balance(run(desc, h)) for h in (1e-4, 5e-5)}


@pytest.mark.xdist_group("cosim_energy")
def test_energy_balance_across_the_three_fmus(energy_runs):
    """Motor electrical energy = copper + friction losses + screw dissipation - screw load
    work + the stored changes (motor magnetic, screw: nut + rotor kinetic and elastic), each
    term the FMU's own integral. Each FMU balances its own books to 1e-6 J; the system's
    residual is the coupling's (the motor's shaft work at the held speed minus the screw's
    drive work at the held torque): under 1e-3 of the ~300 J at 0.1 ms, and first order in h
    (halving h halves it: ratio 1.6 .. 2.4)."""
    a, b = energy_runs[1e-4], energy_runs[5e-5]
    for e in (a, b):
        assert 250 < e["electrical"] < 350
        assert abs(e["motor_own"]) < 1e-6 and abs(e["screw_own"]) < 1e-6
        assert e["residual"] == pytest.approx(e["coupling"], abs=2e-6)
    assert abs(a["relative"]) < 1e-3
    assert 1.6 < a["residual"] / b["residual"] < 2.4
    assert a["load_work"] == pytest.approx(20e3 * 0.010, rel=0.02)  # 20 kN over 10 mm


# ---- the variable-step master ----------------------------------------------------------------
@pytest.fixture(scope="module")
def variable_case(fmus):
    desc = CL.load_step_desc(fmus)
    ref, corr = CL.richardson_reference(desc, h=2e-5)
    r, stats = CL.variable_run(desc, 1e-3)
    n = stats["do_steps"]["screw"]
    rf, nf = CL.fixed_run(desc, CL.LOAD_STEP_STOP / n)
    return desc, ref, corr, r, stats, rf, nf


@pytest.mark.xdist_group("cosim_variable")
def test_variable_step_beats_fixed_step_of_the_same_count(variable_case):
    """A 20 kN load step (5 ms ramp at 20 ms) while holding position, 0.3 s: the variable-step
    master (step doubling, rtol 1e-3) rejects and rolls back steps, and with its doSteps spent
    on the transient it is more accurate than the fixed step with as many doSteps, against a
    Richardson-extrapolated reference (2 y(h/2) - y(h), h = 20 us: the fixed step's O(h) error
    removed; it differs from the one from 10 and 5 us by 0.007 N m, 0.001 rad/s and 5 nm, well
    below the errors compared): the torque error at most half, position and speed errors smaller too."""
    desc, ref, corr, r, stats, rf, nf = variable_case
    assert stats["rejected"] > 0
    assert stats["do_steps"]["screw"] == nf or abs(stats["do_steps"]["screw"] - nf) <= 1
    ev, ef = CL.errors_against(ref, r), CL.errors_against(ref, rf)
    for k in CL.VAR_NAMES:
        assert ev[k] < ef[k], k
    assert ev["motor.shaft.torque"] < 0.5 * ef["motor.shaft.torque"]
    hs = np.array(stats["h_accepted"])
    assert hs.max() / hs.min() > 10  # it did vary


@pytest.mark.xdist_group("cosim_variable")
def test_rollback_restores_every_fmu_exactly(variable_case):
    """The accepted steps of the variable-step run replayed by a fresh master without any
    rollback (two doSteps of h/2 per accepted h) give every recorded value bit for bit: each
    rejected attempt and each trial step h was undone exactly by fmi2SetFMUstate. And a step
    redone after a restore repeats itself bit for bit."""
    desc, ref, corr, r, stats, rf, nf = variable_case
    m = build_master(desc, signals=CL.hold_signals(desc), nominals=CL.NOMINALS)
    try:
        m.initialize(0.0)
        rows = [m.initial_row]
        for h in stats["h_accepted"][:300]:
            m.step(h / 2)
            m.step(h / 2)
            rows.append(m._row())
        rep = m._result(rows)
        for k in r.dtype.names:
            np.testing.assert_array_equal(rep[k], r[k][: len(rep)], err_msg=k)
        saved = m._save()
        m.step(1e-4)
        first = m._row()
        m._restore(saved)
        m.step(1e-4)
        assert m._row() == first
        m._free(saved)
    finally:
        m.close()


# ---- stability -------------------------------------------------------------------------------
CASES = {"torque/jacobi": ("torque", "jacobi", {}), "speed/jacobi": ("speed", "jacobi", {}),
         "split/jacobi": ("split", "jacobi", CL.SPLIT), "torque/gauss-seidel": ("torque", "gauss-seidel", {})}


@pytest.mark.xdist_group("cosim_stability")
@pytest.mark.parametrize("case", list(CASES))
def test_stability_limits(fmus, case):
    """The limits closed_loop.py documents (fmu-pack/doc/closed_loop_limits.json): at the
    bracket's stable end / 1.25 the closed loop is stable, at its unstable end x 1.25 it is
    not; the bracket lies within a factor 1.5 of the independent linear estimate (the spectral
    radius of the same scheme over linear models of the controller, the current loop, the
    rotor and the screw at the operating point that limits)."""
    cau, scheme, kw = CASES[case]
    doc = json.loads(LIMITS.read_text())[case]
    lo, hi = doc["h_stable"], doc["h_unstable"]
    assert lo < hi <= 1.2 * lo
    u_lo, d_lo = stability.run_case(fmus, cau, lo / 1.25, scheme, **kw)
    u_hi, d_hi = stability.run_case(fmus, cau, hi * 1.25, scheme, **kw)
    assert not u_lo, d_lo
    assert u_hi, d_hi
    p = stability.loop_parameters(fmus, cau, kw.get("coupling_stiffness", 0.0),
                                  kw.get("coupling_damping", 0.0))
    est = stability.linear_estimate(p, cau, scheme)
    assert est / 1.5 < math.sqrt(lo * hi) < est * 1.5


def test_linear_analysis_closed_forms():
    """cosim.linear against closed forms: e^{A h} of a damped oscillator; a rigid inertia J fed
    back its own speed through a damping c one exchange late (Jacobi) is the recurrence
    w_{k+1} = w_k - (c h / J) w_{k-1}, stable for c h / J < 1; stepped after its source
    (Gauss-Seidel) it is forward Euler, stable for c h / J < 2."""
    A = np.array([[0.0, 1.0], [-4.0, -0.1]])
    h, z, w = 0.3, 0.05, math.sqrt(4 - 0.0025)
    e = linear.expm(A * h)
    assert e[0, 0] == pytest.approx(math.exp(-z * h) * (math.cos(w * h) + z / w * math.sin(w * h)), rel=1e-12)
    J, c = 1.4e-3, 1.0
    motor = linear.Lti("motor", np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                       np.array([[-c]]), ("shaft.speed",), ("shaft.torque",))
    screw = linear.screw_torque_driven_lti(J)
    conns = [("motor.shaft.torque", "screw.drive.torqueCommand"),
             ("screw.drive.speed", "motor.shaft.speed")]
    assert linear.stability_limit([motor, screw], conns, 1e-5, 1e-1) == pytest.approx(J / c, rel=2e-3)
    assert linear.stability_limit([motor, screw], conns, 1e-5, 1e-1, "gs",
                                  ["screw", "motor"]) == pytest.approx(2 * J / c, rel=2e-3)
