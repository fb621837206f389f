"""End-to-end tests of the FMUs through fmpy (the roller screws' physics; the FMI contract of
every FMU, the gear pair's included): validation, default experiments against
the seed formulas, FMU state round trip, torque-driven runs, input tables, binary hygiene."""

import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import FMU_NAMES, ROLLER_SCREWS

RPM = 2 * math.pi / 60
DEG = math.pi / 180


@pytest.mark.parametrize("name", FMU_NAMES)
def test_validation_finds_nothing(fmus, name):
    # fmpy checks the XML against the FMI 2.0 XSD and the model structure rules.
    assert validate_fmu(fmus[name]) == []


@pytest.fixture(scope="module")
def default_run(fmus):
    """Each default experiment, output at DefaultExperiment's stepSize (0.1 ms, 0.1 ms, 1 ms;
    left to itself fmpy would double the interval until at most 1000 points remain), simulated
    once for the tests that check different things on it; they share an xdist group so that
    one worker runs them all. The results are read-only."""
    runs = {}

    def get(name):
        if name not in runs:
            step = float(read_model_description(fmus[name]).defaultExperiment.stepSize)
            runs[name] = simulate_fmu(fmus[name], output_interval=step)
            runs[name].flags.writeable = False
        return runs[name]

    return get


shares_default_runs = pytest.mark.xdist_group("default_runs")


@shares_default_runs
@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_default_experiment_simulates(fmus, default_run, name):
    md = read_model_description(fmus[name])
    exp = md.defaultExperiment
    r = default_run(name)
    assert r["time"][-1] == pytest.approx(float(exp.stopTime), abs=1e-12)
    for field in r.dtype.names:
        assert np.all(np.isfinite(r[field])), field
    # Ramp then hold: the drive ends at the baseline speed, the load has moved forward.
    assert r["ramp.factor"][0] == 0.0 and r["ramp.factor"][-1] == 1.0
    assert r["load.position"][-1] > 0


@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_fmpy_command_line_simulates_the_baseline(fmus, name, tmp_path):
    # `fmpy simulate X.fmu` with no inputs runs the seed's baseline operating point.
    out = tmp_path / "out.csv"
    subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", fmus[name], "--output-file", str(out)], check=True, capture_output=True, timeout=300)
    data = np.genfromtxt(out, delimiter=",", names=True)
    md = read_model_description(fmus[name])
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "input"}
    assert data["time"][-1] == pytest.approx(float(md.defaultExperiment.stopTime))
    assert data["drivespeed"][-1] == pytest.approx(start["drive.speedCommand"], rel=1e-9)
    assert data["threadAxialForce" if "threadAxialForce" in data.dtype.names else "stage2threadAxialForce"][-1] == pytest.approx(-start["load.force"], rel=2e-3)


def window(r, t0, t1):
    return (r["time"] >= t0 - 1e-12) & (r["time"] <= t1 + 1e-12)


@shares_default_runs
def test_inverted_steady_state_against_seed001(default_run):
    r = default_run("InvertedRollerScrew")  # output every 0.1 ms
    w = window(r, 0.1, 0.2)
    wn = 1200 * RPM
    km = 22.5 / 7.5
    orbit = np.mean(r["rollerOrbitSpeed"][w])
    spin = np.mean(r["rollerSpinSpeed"][w])
    t, x = r["time"][w], r["load.position"][w]
    v = (x[-1] - x[0]) / (t[-1] - t[0])
    # seed 001 Eqs.: omega_p = (k_m+2)/(2(k_m+1)) omega_n, omega_r = k_m omega_p, v = omega_n n_n P / 2 pi
    # (roller level: the speeds are states. The gears lock spin to km orbit; the orbit creeps
    # slightly behind the kinematics while the nut-side flanks slide, 0.06 %.)
    assert orbit == pytest.approx((km + 2) / (2 * (km + 1)) * wn, rel=2e-3)
    assert orbit < (km + 2) / (2 * (km + 1)) * wn
    assert spin == pytest.approx(km * orbit, rel=1e-4)
    assert v == pytest.approx(wn * 3 * 1.5e-3 / (2 * math.pi), rel=2e-3)
    # Table 3 of seed 001 rounds the theory to 78.50 rad/s, 235.50 rad/s, 89.95 mm/s.
    assert orbit == pytest.approx(78.50, rel=1e-3)
    assert spin == pytest.approx(235.50, rel=1e-3)
    assert v * 1e3 == pytest.approx(89.95, rel=1e-3)


@shares_default_runs
def test_two_stage_against_seed003_table2(default_run):
    r = default_run("TwoStageRollerScrew")  # output every 1 ms
    w = window(r, 0.9, 2.7)
    t = r["time"][w]

    def mean_speed(field):
        x = r[field][w]
        return (x[-1] - x[0]) / (t[-1] - t[0])

    # Theoretical column of seed 003 Table 2 at 800 deg/s.
    assert mean_speed("intermediate.position") * 1e3 == pytest.approx(44.44, rel=1e-3)
    assert mean_speed("load.position") * 1e3 == pytest.approx(88.88, rel=1e-3)
    # The orbit creeps behind the kinematics while the screw-side flanks slide (0.1 %); the ring
    # gears hold spin = 5 orbit.
    for stage in ("stage1", "stage2"):
        orbit = np.mean(r[f"{stage}.rollerOrbitSpeed"][w])
        assert orbit / DEG == pytest.approx(300.0, rel=5e-3)
        assert orbit / DEG < 300.0
        assert np.mean(r[f"{stage}.rollerSpinSpeed"][w]) == pytest.approx(5 * orbit, rel=1e-4)


@shares_default_runs
def test_standard_kinematics(default_run):
    r = default_run("RollerScrew")  # output every 0.1 ms
    w = window(r, 0.1, 0.2)
    ws = 1200 * RPM
    # seed 003 single stage: omega_c = omega_s d_s / (2 (d_s + d_r)), omega_R = (d_s + 2 d_r)/d_r omega_c
    # (our default: seed 000's design made helix-consistent, d_s = 27 mm, d_r = 9 mm, d_n = 45 mm)
    oc = ws * 27 / (2 * 36)
    # (the orbit creeps 0.55 % behind it while the screw-side flanks slide; the ring gears
    # hold the spin at 45 / 9 orbit)
    orbit = np.mean(r["rollerOrbitSpeed"][w])
    assert orbit == pytest.approx(oc, rel=1e-2) and orbit < oc
    assert np.mean(r["rollerSpinSpeed"][w]) == pytest.approx(45 / 9 * orbit, rel=1e-4)
    t, x = r["time"][w], r["load.position"][w]
    assert (x[-1] - x[0]) / (t[-1] - t[0]) == pytest.approx(ws * 5 * 2.5e-3 / (2 * math.pi), rel=2e-3)


@shares_default_runs
def test_static_load_and_torque_consistent(default_run):
    r = default_run("InvertedRollerScrew")
    f, k, te = r["threadAxialForce"][-1], r["axialStiffness"][-1], r["transmissionError"][-1]
    assert f == pytest.approx(20e3, rel=1e-3)
    # The ideal torque F L / 2 pi over the efficiency the friction leaves (roller level): above
    # it by the rolling and sliding losses, below it over the efficiency of a sliding screw of
    # the same lead angle with the static friction coefficient on both flanks, the worst a
    # rolling screw can be: tan(lambda) / tan(lambda + atan(mu_s / cos(beta))).
    ideal = 20e3 * 4.5e-3 / (2 * math.pi)
    lam = math.atan(3 * 1.5 / (math.pi * 22.5))
    sliding = math.tan(lam) / math.tan(lam + math.atan(0.15 / math.cos(math.pi / 4)))
    assert 1.05 * ideal < r["drive.torque"][-1] < ideal / sliding
    # The efficiency (after the ramp) is the load's work over the drive's, here computed from
    # the port outputs alone: 20 kN over the load's travel, the trapezoidal integral of torque
    # times speed (output every 0.1 ms).
    after = r["time"] >= 0.1 - 1e-12
    t, x = r["time"][after], r["load.position"][after]
    drive_work = np.trapezoid(r["drive.torque"][after] * r["drive.speed"][after], t)
    assert r["energy.efficiency"][-1] == pytest.approx(20e3 * (x[-1] - x[0]) / drive_work, rel=1e-4)
    # The nut body between its bearing and the engagement stretches by F L / (E A): A the ring
    # between the nut's root (d_s + 2 d_r + 2 h_f) and outer diameters, L from the support
    # (30 mm behind the stroke) to the position, E 212 GPa (the defaults, by hand).
    member = r["memberDeflection"][-1]
    area = math.pi / 4 * (50e-3**2 - (37.5e-3 + 2 * 0.23 * 1.5e-3) ** 2)
    length = 63e-3 + r["load.position"][-1] + 30e-3
    assert member == pytest.approx(f * length / (212e9 * area), rel=2e-2)
    # The screw lags by that and by the threads' deflection. For a curve F ~ u^p with
    # 1 <= p <= 3/2 (linear teeth and bodies, Hertz), u = p F / k_tangent.
    assert te < 0 and 1.0 <= -(te + member) * k / f <= 1.5
    # Equal load sharing over 9 rollers: Q = F / (n cos(beta) cos(lambda)) on the rolling screw
    # side; the nut side slides axially and its friction adds to the load it carries.
    lam = math.atan(3 * 1.5 / (math.pi * 22.5))
    q = 20e3 / (9 * math.cos(math.pi / 4) * math.cos(lam))
    # Roller level: the nut side slides along its flank and its friction adds to the normal
    # loads. The loaded flanks of both sides are parallel and carry the same force; the
    # friction, lying in the nut flank, is carried by the screw side's back flank.
    fs, fn = r["screwContactForce"][-1], r["nutContactForce"][-1]
    back = r["screwBackFlankForce"][-1]
    assert q < fs < 1.25 * q and q < fn < 1.25 * q
    assert abs(fn - (fs - back)) < 0.01 * q
    assert back == pytest.approx(r["nutFrictionForce"][-1], rel=5e-2)
    # The stage's mean contact force lies in the same band as both sides'.
    assert q < r["threadContactForce"][-1] < 1.25 * q


def parameters(md):
    """The start values of the Real and Integer parameters (the designs under test)."""
    return {
        v.name: float(v.start)
        for v in md.modelVariables
        if v.causality == "parameter" and v.type in ("Real", "Integer") and v.start is not None
    }


def tube(d, bore):
    """Second moment of area and area of a tube (a rod for bore 0)."""
    return math.pi / 64 * (d**4 - bore**4), math.pi / 4 * (d**2 - bore**2)


def stepped_fixed_free_euler(e, seg1, seg2):
    """Euler load of a fixed-free column of two segments (I, A, l), segment 1 at the fixed end
    (Timoshenko and Gere 2.9): the smallest root of cos(k1 l1) cos(k2 l2) - k1/k2 sin(k1 l1)
    sin(k2 l2), k_i = sqrt(P / (E I_i)); scanned upward in 0.1 % steps, then bisected."""
    (i1, _, l1), (i2, _, l2) = seg1, seg2

    def g(p):
        k1, k2 = math.sqrt(p / (e * i1)), math.sqrt(p / (e * i2))
        return math.cos(k1 * l1) * math.cos(k2 * l2) - k1 / k2 * math.sin(k1 * l1) * math.sin(k2 * l2)

    lo = 0.1 * math.pi**2 * e * min(i1, i2) / (2 * (l1 + l2)) ** 2
    while g(lo * 1.001) > 0:
        lo *= 1.001
    hi = lo * 1.001
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def critical_load(p, stages):
    """The column's critical load from geometry and material (seed 003, as src/physics/roller_screw/threads.rs
    `column` documents): slenderness lambda = mu_1 mu_2 L / i of the thinnest section at its
    root diameter; sigma_c = pi^2 E / lambda^2 above the proportional slenderness, a - b lambda
    down to the yield strength, then the yield strength; F_c = sigma_c A. The two-stage screw
    is a stepped fixed-free column (stage 1 at the base), mu_2 from its Euler load."""
    e, mu1 = p["material.youngsModulus"], p["strength.endFactor"]
    segs = []
    for s in stages:
        d = p[f"{s}screwPitchDiameter"] - 2 * p[f"{s}dedendumRatio"] * p[f"{s}pitch"]
        segs.append((*tube(d, p[f"{s}screwBore"]), p[f"{s}screwLength"]))
    thin = min(segs, key=lambda sg: sg[0])
    length = sum(sg[2] for sg in segs)
    radius = math.sqrt(thin[0] / thin[1])
    if len(segs) == 2:
        euler = stepped_fixed_free_euler(e, segs[0], segs[1])
        # Between the Euler loads of uniform fixed-free columns of the thin and the thick section.
        thick = max(segs, key=lambda sg: sg[0])
        assert math.pi**2 * e * thin[0] / (2 * length) ** 2 < euler < math.pi**2 * e * thick[0] / (2 * length) ** 2
        mu2 = math.pi / (mu1 * length) * math.sqrt(e * thin[0] / euler)
    else:
        mu2 = 1.0
    lam = mu1 * mu2 * length / radius
    a, b, fy = p["material.bucklingA"], p["material.bucklingB"], p["material.yieldStrength"]
    if lam > p["material.proportionalSlenderness"]:
        sigma = math.pi**2 * e / lam**2
    elif lam >= max((a - fy) / b, 0.0):
        sigma = a - b * lam
    else:
        sigma = fy
    return sigma * thin[1]


@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_thread_outputs_consistent_with_the_load(fmus, name):
    md = read_model_description(fmus[name])
    names = {v.name for v in md.modelVariables}
    stages = ["stage1.", "stage2."] if "stage1.pitch" in names else [""]
    base = -float(next(v.start for v in md.modelVariables if v.name == "load.force"))
    for model in (0, 1):
        check_thread_outputs(fmus[name], md, stages, base, model)


# How far the stage thread force may be from the applied load at the end of the runs below:
# the lumped model starts in static equilibrium and stays there (observed below 1e-5); the
# roller level starts without friction and radial float and rings (observed at 0.1 s: below
# 5e-4 in every FMU; the two-stage rings by 3 % at 10 ms, hence its 0.1 s runs).
FORCE_TOL = {0: 1e-4, 1: 2e-3}
STOP = {0: 0.01, 1: 0.1}


def check_thread_outputs(path, md, stages, base, model):
    p = parameters(md)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"] + ["strength.criticalLoad"]
    res = {}
    for load in (0.5 * base, base):
        start = {"load.force": -load, "ramp.duration": 0.0, "dynamics.model": model}
        res[load] = simulate_fmu(path, start_values=start, stop_time=STOP[model], output=outputs)
    lo, hi = res[0.5 * base], res[base]
    tol = FORCE_TOL[model]
    for p_ in stages:
        n = int(p[f"{p_}engagedThreads"])
        for side in ("nutThreadShare", "screwThreadShare"):
            shares = np.array([hi[f"{p_}{side}[{i}]"][-1] for i in range(1, n + 1)])
            assert shares.sum() == pytest.approx(1.0, rel=1e-6) and np.all(shares >= 0)
            assert shares[0] > 1.0 / n  # same-side loading: the supported end carries most
        assert hi[f"{p_}axialStiffness"][-1] > lo[f"{p_}axialStiffness"][-1]  # stiffens with load
        # Hertz: peak pressure ~ Q^(1/3), the shares change little with load.
        ratio = hi[f"{p_}maxContactPressure"][-1] / lo[f"{p_}maxContactPressure"][-1]
        assert ratio == pytest.approx(2 ** (1 / 3), rel=0.03)
        ds, bore = p[f"{p_}screwPitchDiameter"], p[f"{p_}screwBore"]
        root = ds - 2 * p[f"{p_}dedendumRatio"] * p[f"{p_}pitch"]
        lead = p[f"{p_}screwStarts"] * p[f"{p_}pitch"]
        for load, r in res.items():
            # Each stage carries the applied load (the stages are in series).
            assert r[f"{p_}threadAxialForce"][-1] == pytest.approx(load, rel=tol)
            # Core stress of seed 003 on the pitch diameter's section, from the applied load.
            assert r[f"{p_}coreStress"][-1] == pytest.approx(load / tube(ds, bore)[1], rel=tol)
            # Von Mises at the root diameter with the stage's ideal torque F L / 2 pi.
            polar = 2 * tube(root, bore)[0]
            sigma = load / tube(root, bore)[1]
            tau = lead * load / (2 * math.pi) * (root / 2) / polar
            assert r[f"{p_}equivalentStress"][-1] == pytest.approx(math.hypot(sigma, math.sqrt(3) * tau), rel=tol)
    # Buckling: the critical load from geometry and material, over the applied load.
    fc = critical_load(p, stages)
    for load, r in res.items():
        assert r["strength.criticalLoad"][-1] == pytest.approx(fc, rel=1e-9)
        assert r["strength.bucklingSafetyFactor"][-1] == pytest.approx(fc / load, rel=tol)


def test_thread_modification_parameter_unloads_its_thread(fmus):
    common = {"ramp.duration": 0.0}
    plain = simulate_fmu(fmus["InvertedRollerScrew"], start_values=common, stop_time=0.01)
    relieved = simulate_fmu(
        fmus["InvertedRollerScrew"], start_values={**common, "nutThreadModification[1]": 3e-6}, stop_time=0.01
    )
    assert relieved["nutThreadShare[1]"][-1] < 0.8 * plain["nutThreadShare[1]"][-1]
    # The load moves to the other threads; the total is unchanged.
    assert sum(relieved[f"nutThreadShare[{i}]"][-1] for i in range(1, 13)) == pytest.approx(1.0, rel=1e-6)
    # A more compliant curve: the screw lags more under the same load.
    assert relieved["transmissionError"][-1] < plain["transmissionError"][-1]


@shares_default_runs
def test_energy_balance(default_run):
    for name in ROLLER_SCREWS:
        r = default_run(name)
        residual = r["energy.driveWork"] + r["energy.loadWork"] - r["energy.dissipated"] - (r["energy.stored"] - r["energy.stored"][0])
        assert np.max(np.abs(residual)) <= 1e-6 * np.max(np.abs(r["energy.driveWork"])), name


def test_torque_driven_run(fmus):
    # 20 N m against the 20 kN load torque of F L / 2 pi = 14.3 N m (18.25 N m with the flank
    # friction losses): the drive accelerates (from 1 mm before the backward end: the 126 mm
    # stroke holds the run).
    r = simulate_fmu(
        fmus["InvertedRollerScrew"],
        start_values={"drive.torqueDriven": True, "drive.torqueCommand": 20.0, "stroke.startPosition": 1e-3},
        output_interval=1e-4,
    )
    assert r["drive.speed"][-1] > 10.0
    assert r["load.velocity"][-1] > 0.0
    # Kinematics still hold at the speed the drive reached: the orbit over the drive speed,
    # mean over the last 50 ms (the instantaneous ratio rings by +-2.4e-3 about it near
    # 12000 rpm, with the member compliance on or off alike; its mean lags by 7e-4).
    late = r["time"] >= 0.15
    ratio = r["rollerOrbitSpeed"][late] / r["drive.speed"][late]
    assert np.mean(ratio) == pytest.approx(0.625, rel=1e-3)
    # And energy is conserved with the drive inertia's kinetic energy included.
    res = r["energy.driveWork"] + r["energy.loadWork"] - r["energy.dissipated"] - (r["energy.stored"] - r["energy.stored"][0])
    assert abs(res[-1]) <= 1e-6 * abs(r["energy.driveWork"][-1])


def test_input_table(fmus):
    # A speed step from 1200 rpm to 600 rpm at 0.15 s and a load change, as an fmpy input table.
    t = np.array([0.0, 0.15, 0.15, 0.3])
    inp = np.array(
        list(zip(t, [1200 * RPM, 1200 * RPM, 600 * RPM, 600 * RPM], [-20e3, -20e3, -10e3, -10e3])),
        dtype=[("time", np.float64), ("drive.speedCommand", np.float64), ("load.force", np.float64)],
    )
    r = simulate_fmu(fmus["InvertedRollerScrew"], stop_time=0.3, input=inp, output_interval=1e-3)
    late = r["time"] > 0.2
    assert np.allclose(r["drive.speed"][late], 600 * RPM, rtol=1e-12)
    # The rollers follow the step within a few ms (their speeds are states).
    settled = r["time"] > 0.25
    # (the orbit creeps 0.06 % behind the kinematics while the nut-side flanks slide)
    assert np.allclose(r["rollerOrbitSpeed"][settled], 0.625 * 600 * RPM, rtol=2e-3)
    assert np.mean(r["rollerOrbitSpeed"][settled]) == pytest.approx(0.625 * 600 * RPM, rel=1e-3)
    assert r["threadAxialForce"][-1] == pytest.approx(10e3, rel=0.02)


def _run(slave, t0, t1, dt, vrs):
    out = []
    n = round((t1 - t0) / dt)
    for i in range(n):
        t = t0 + i * dt
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        out.append(slave.getReal(vrs))
    return np.array(out)


def _slave(path, name):
    md = read_model_description(path)
    unzipdir = extract(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    return s, vrs


@pytest.mark.parametrize("name", FMU_NAMES)
def test_serialized_state_restores_bit_identically_in_fresh_instance(fmus, name):
    a, vrs = _slave(fmus[name], "a")
    stop = float(read_model_description(fmus[name]).defaultExperiment.stopTime)
    dt = stop / 200
    _run(a, 0.0, stop / 2, dt, vrs)
    state = a.getFMUstate()
    blob = a.serializeFMUstate(state)
    a.freeFMUstate(state)
    first = _run(a, stop / 2, stop, dt, vrs)

    b, _ = _slave(fmus[name], "b")
    restored = b.deSerializeFMUstate(blob)
    b.setFMUstate(restored)
    b.freeFMUstate(restored)
    second = _run(b, stop / 2, stop, dt, vrs)
    assert first.tobytes() == second.tobytes()  # bit for bit

    # A corrupted blob is refused (checksum), a state of another FMU too.
    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0x01
    with pytest.raises(Exception):
        b.deSerializeFMUstate(bytes(bad))
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_state_of_another_fmu_is_refused(fmus):
    a, _ = _slave(fmus["InvertedRollerScrew"], "a")
    blob = a.serializeFMUstate(a.getFMUstate())
    b, _ = _slave(fmus["RollerScrew"], "b")
    with pytest.raises(Exception):
        b.deSerializeFMUstate(blob)


def test_bad_parameter_is_refused_with_message(fmus):
    # Run in a child process: fmpy 0.3.32's native logger proxy keeps the last custom logger
    # in a global, so after a simulate_fmu(logger=...) returns, any later message from any
    # FMU in the same process calls a freed callback and crashes inside fmpy's logging.so
    # (reproduced with fmpy's public API alone; not a fault of the FMU).
    code = f"""
import sys
from fmpy import simulate_fmu
messages = []
def logger(env, name, status, category, message):
    messages.append((category.decode(), message.decode()))
try:
    simulate_fmu({fmus["InvertedRollerScrew"]!r}, start_values={{"rollerCount": 12}}, logger=logger)
    sys.exit("not refused")
except Exception:
    pass
ok = any(c == "logStatusError" and "do not fit" in m for c, m in messages)
print(messages)
sys.exit(0 if ok else 1)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr


def test_overload_runs_and_a_runaway_step_is_discarded_in_bounded_time(fmus):
    # Overload within the thread curve's extension (2.5 times maxLoad) simply runs; a drive
    # torque of 1000 N m against 120 kN (86 N m would hold it) runs away, and one
    # communication step over the whole experiment ends at the work or wall-clock limit
    # with fmi2Discard instead of running for minutes. In a child process (fmpy's logger,
    # see test_bad_parameter_is_refused_with_message) with a generous timeout: a guard
    # against a hang, not a speed test.
    code = f"""
import json, sys
from fmpy import simulate_fmu
over = simulate_fmu({fmus["InvertedRollerScrew"]!r}, start_values={{"load.force": -150e3}}, output_interval=1e-4)
messages = []
def logger(env, name, status, category, message):
    messages.append((status, category.decode(), message.decode()))
run = simulate_fmu({fmus["RollerScrew"]!r}, output_interval=0.2, logger=logger,
                   start_values={{"drive.torqueDriven": True, "drive.torqueCommand": 1000.0, "load.force": -120e3}},
                   output=["load.position", "drive.speed", "solver.stepCount", "solver.rejectedSteps"])
print(json.dumps(dict(
    over_end=float(over["time"][-1]), over_position=float(over["load.position"][-1]),
    over_finite=bool(all(float(x) == float(x) for x in over["load.position"])),
    run_end=float(run["time"][-1]), run_position=float(run["load.position"][-1]),
    run_steps=int(run["solver.stepCount"][-1] + run["solver.rejectedSteps"][-1]),
    messages=messages)))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["over_end"] == pytest.approx(0.2, abs=1e-12) and out["over_finite"]
    assert out["over_position"] > 0.01  # the screw still advances (13 mm at 20 kN)
    discards = [m for s, c, m in out["messages"] if c == "logStatusDiscard"]
    assert len(discards) == 1, out["messages"]
    msg = discards[0]
    assert "fmi2DoStep from 0 s to 0.2 s discarded" in msg
    assert ("solver.maxStepsPerCommunicationStep" in msg) or ("solver.maxWallTimePerCommunicationStep" in msg), msg
    assert "load.force -120.0000 kN" in msg and "maxContactPressure" in msg and "drive.speed" in msg
    # fmpy stopped at the last successful time, where the FMU stays, and kept its outputs.
    assert 0 < out["run_end"] < 0.2
    assert f"last successful time {out['run_end']!r} s" in msg or f"last successful time {out['run_end']} s" in msg
    assert out["run_position"] > 0.1  # it did run away
    assert out["run_steps"] <= 500_000


@pytest.mark.parametrize("name", FMU_NAMES)
def test_binary_hygiene(fmus, name, tmp_path):
    with zipfile.ZipFile(fmus[name]) as z:
        names = z.namelist()
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{name}.so" in names
        assert "documentation/index.html" in names
        assert not any("\\" in n or n.startswith("./") or n.startswith("/") for n in names)
        z.extract(f"binaries/linux64/{name}.so", tmp_path)
        html = z.read("documentation/index.html").decode()
    so = tmp_path / "binaries" / "linux64" / f"{name}.so"
    ldd = subprocess.run(["ldd", str(so)], capture_output=True, text=True, check=True).stdout
    libs = {line.split()[0] for line in ldd.splitlines() if line.strip()}
    allowed = ("linux-vdso", "libc.so", "libm.so", "libgcc_s.so", "ld-linux", "/lib64/ld-linux")
    assert all(any(lib.startswith(a) or a in lib for a in allowed) for lib in libs), libs
    nm = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True).stdout
    exported = [line.split()[-1] for line in nm.splitlines() if line.split()[1] in "TtDdBbRr"]
    assert exported and all(s.startswith("fmi2") for s in exported), [s for s in exported if not s.startswith("fmi2")]
    assert len(exported) == 44  # every function of fmi2Functions.h
    # The documentation lists every variable of the model description.
    md = read_model_description(fmus[name])
    for v in md.modelVariables:
        assert f"<code>{v.name}</code>" in html, v.name


def test_every_roller_outputs(fmus):
    # dynamics.model = 2: each roller its own states; with 8 rollers on 45 screw-gear teeth
    # they mesh out of phase, and on 3 starts each sees the helices 3 j / 8 pitch further. The
    # per-roller outputs are named roller[k].*, their mean is the stage output. Without the
    # discrete engagement all rollers share the load within a per cent; with it each roller's
    # share follows its engaged ridge count kappa = N_eff / N_mean. The default window (L - c =
    # 11.5 P, c = P / 2) leaves kappa only its first harmonic, 1 + a cos(2 pi phase / P + t)
    # (physics.md, Discrete thread engagement), and the eight rollers sample it at eight phases
    # P / 8 apart: the spread of their shares, (max - min) / mean, lies between cos(pi / 8) 2a
    # and 2a, 2a = engagementFluctuation (2 % above for the dynamics 0.02 s after the ramp).
    names = [f"roller[{k}].screwContactForce" for k in range(1, 10)]
    for engagement in [False, True]:
        r = simulate_fmu(
            fmus["InvertedRollerScrew"],
            start_values={"dynamics.model": 2, "rollerCount": 8, "ramp.duration": 0.02,
                          "discreteEngagement": engagement},
            stop_time=0.04,
            output=names + ["screwContactForce", "roller[8].spinSpeed", "rollerSpinSpeed", "engagementFluctuation"],
        )
        per_roller = np.array([r[n][-1] for n in names[:8]])
        assert np.mean(per_roller) == pytest.approx(r["screwContactForce"][-1], rel=1e-12)
        spread = np.abs(per_roller / np.mean(per_roller) - 1)
        if engagement:
            fluctuation = r["engagementFluctuation"][-1]
            share_spread = (np.max(per_roller) - np.min(per_roller)) / np.mean(per_roller)
            assert np.cos(np.pi / 8) * fluctuation <= share_spread <= 1.02 * fluctuation, (share_spread, fluctuation)
        else:
            assert np.all(spread < 0.01)
        assert r["roller[9].screwContactForce"][-1] == 0.0  # no ninth roller
        assert r["roller[8].spinSpeed"][-1] == pytest.approx(r["rollerSpinSpeed"][-1], rel=1e-3)


@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_statistics_do_not_depend_on_the_output_interval(fmus, name):
    """Transmission-error statistics, efficiency and energy account of each default experiment
    with output intervals from the default experiment's step to longer than the run (a single
    communication step): they come from every accepted integrator step, so they agree."""
    md = read_model_description(fmus[name])
    step, stop = float(md.defaultExperiment.stepSize), float(md.defaultExperiment.stopTime)
    names = ["transmissionErrorPeakToPeak", "transmissionErrorMean", "transmissionErrorMin",
             "transmissionErrorMax", "energy.efficiency", "energy.driveWork", "energy.dissipated"]
    runs = {}
    for interval in [step, 100 * step, 5 * stop]:
        r = simulate_fmu(fmus[name], output_interval=interval, output=names)
        assert r["time"][-1] == pytest.approx(stop)
        runs[interval] = {n: r[n][-1] for n in names}
    fine = runs[step]
    assert fine["transmissionErrorPeakToPeak"] > 0 and fine["energy.efficiency"] > 0.5, fine
    for interval, s in runs.items():
        # The integrator's steps depend a little on where the communication points cut them.
        assert s["transmissionErrorPeakToPeak"] == pytest.approx(fine["transmissionErrorPeakToPeak"], rel=0.05), interval
        for n in names[1:]:
            assert s[n] == pytest.approx(fine[n], rel=1e-4), (interval, n)
    # The spectrum in orders comes from the same accepted steps: every amplitude agrees within
    # 5 % of the peak to peak (the orders' amplitudes are fractions of it).
    orders = ["transmissionErrorDriveOrder", "transmissionErrorOrbitOrder", "transmissionErrorRollerPassOrder",
              "transmissionErrorSpinOrder", "transmissionErrorMeshOrder", "transmissionErrorEngagementOrder"]
    spectra = {i: simulate_fmu(fmus[name], output_interval=i, output=orders) for i in [step, 5 * stop]}
    p2p = fine["transmissionErrorPeakToPeak"]
    for n in orders:
        a, b = spectra[step][n][-1], spectra[5 * stop][n][-1]
        assert 0 <= a <= 2 * p2p and abs(a - b) <= 0.05 * p2p, (n, a, b, p2p)


def run_logged(path, start_values, stop_time, outputs, timeout=300):
    """simulate_fmu in a child process (fmpy's logger proxy, see
    test_bad_parameter_is_refused_with_message; and a guard against a hang): the final values
    of `outputs` and the logged (category, message) pairs."""
    code = f"""
import json
from fmpy import simulate_fmu
messages = []
def logger(env, name, status, category, message):
    messages.append((category.decode(), message.decode()))
r = simulate_fmu({str(path)!r}, start_values={start_values!r}, stop_time={stop_time!r}, output_interval=1e-3,
                 output={outputs!r}, logger=logger, debug_logging=False)
print(json.dumps({{"final": {{k: float(r[k][-1]) for k in {outputs!r}}}, "time": float(r["time"][-1]), "messages": messages}}))
"""
    import json

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


ENVELOPE_OUTPUTS = ["load.position", "stroke.remainingForward", "stroke.remainingBackward", "stroke.stopForce",
                    "energy.driveWork", "energy.loadWork", "energy.dissipated", "energy.stored", "drive.speed"]


@pytest.mark.parametrize("model", [0, 1])
def test_inverted_back_driven_by_its_load_runs_to_the_end_stop(fmus, model):
    # Torque-driven with no torque command: the 20 kN load back-drives the screw from 2 mm
    # before the backward end stop into it, where it comes to rest (the stop carries the load).
    r = run_logged(fmus["InvertedRollerScrew"],
                   {"drive.torqueDriven": True, "drive.torqueCommand": 0.0, "dynamics.model": model,
                    "stroke.startPosition": 2e-3},
                   0.6, ENVELOPE_OUTPUTS)
    f = r["final"]
    warnings = [m for c, m in r["messages"] if "end stop reached at the backward end" in m]
    assert len(warnings) == 1, r["messages"]
    assert "remaining stroke" in warnings[0]
    assert r["time"] == pytest.approx(0.6)
    # Remaining stroke about zero at that end: the stop's penetration under 20 kN at 1000 N/um.
    assert -1e-4 < f["stroke.remainingBackward"] < 0.0, f
    assert f["stroke.remainingForward"] == pytest.approx(0.126 - f["stroke.remainingBackward"], rel=1e-9)
    # The stop carries the load; the drive inertia still rattles on the lightly damped threads.
    assert f["stroke.stopForce"] == pytest.approx(20e3, rel=0.15)
    assert abs(f["drive.speed"]) < 50.0, "come to rest"


@pytest.mark.parametrize("model", [0, 1])
def test_an_end_stop_hit_at_speed_passes_the_contact_law_and_is_discarded(fmus, model):
    # From mid-stroke the load accelerates the screw for 63 mm: it hits the stop at about
    # 0.4 m/s, the impact loads the threads far past their static capacity, the peak Hertz
    # pressure passes material.pressureLimit, and the next step is discarded with a message
    # that names the load and the pressure (the FMU stays at the last good time).
    r = run_logged(fmus["InvertedRollerScrew"],
                   {"drive.torqueDriven": True, "drive.torqueCommand": 0.0, "dynamics.model": model},
                   0.6, ENVELOPE_OUTPUTS)
    messages = [m for _, m in r["messages"]]
    discards = [m for c, m in r["messages"] if c == "logStatusDiscard"]
    assert sum("end stop reached at the backward end" in m for m in messages) == 1, messages
    assert len(discards) == 1, messages
    assert "the peak contact pressure" in discards[0] and "(material.pressureLimit)" in discards[0], discards
    assert "load.force" in discards[0]
    assert r["time"] < 0.6
    assert r["final"]["stroke.remainingBackward"] < 0.0


def test_speed_driven_run_stops_at_the_stroke_end(fmus):
    # 5 s at 1200 rpm (lumped): the screw travels 90 mm/s and reaches the forward end stop
    # after about 0.7 s. A speed-driven drive is an ideal speed source: it keeps turning, so the
    # stop and the threads in series take the further travel and the load grows without bound,
    # past the static capacity (warned once) until the flanks' peak pressure passes
    # material.pressureLimit, where the elastic contact law ends: the next step is discarded.
    r = run_logged(fmus["InvertedRollerScrew"], {"dynamics.model": 0}, 5.0,
                   ENVELOPE_OUTPUTS + ["threadAxialForce", "load.velocity", "maxContactPressure"])
    f = r["final"]
    messages = [m for _, m in r["messages"]]
    assert sum("end stop reached at the forward end" in m for m in messages) == 1, messages
    assert sum("exceeds the static load capacity" in m for m in messages) == 1, messages
    discards = [m for c, m in r["messages"] if c == "logStatusDiscard"]
    assert len(discards) == 1 and "(material.pressureLimit)" in discards[0], messages
    assert 0.7 < r["time"] < 5.0
    assert f["maxContactPressure"] > 8.4e9
    # Pressed into the forward stop: the threads carry about what the stop does (the member,
    # still decelerating, takes the rest), and the energy account still closes where the run
    # stopped.
    assert -f["stroke.remainingForward"] > 0.0
    assert f["threadAxialForce"] == pytest.approx(-f["stroke.stopForce"], rel=0.1)
    res = f["energy.driveWork"] + f["energy.loadWork"] - f["energy.dissipated"] - f["energy.stored"]
    assert abs(res) < 1e-6 * abs(f["energy.driveWork"])


def test_speed_limit_and_load_capacity_are_warned(fmus):
    # 10000 rad/s passes the inverted screw's speed factor (its screw does not turn, so the
    # whirl limit does not apply, issue 23: no whirl warning though the speed is above the
    # screw's bending frequency, about 3100 rad/s); a 60 kN load its static capacity (about
    # 39 kN). Lumped, short runs.
    r = run_logged(fmus["InvertedRollerScrew"],
                   {"dynamics.model": 0, "drive.speedCommand": 10000.0, "ramp.duration": 0.01, "load.force": -60e3},
                   0.008, ["speed.speedFactor", "speed.criticalSpeed", "speed.permissibleSpeed",
                           "speed.speedFactorLimit", "rating.staticLoad", "rating.life"])
    messages = [m for _, m in r["messages"]]
    for what in ["speed factor", "exceeds the static load capacity"]:
        assert sum(what in m for m in messages) == 1, (what, messages)
    assert sum("critical (whirling) speed" in m for m in messages) == 0, messages
    f = r["final"]
    assert 2500 < f["speed.criticalSpeed"] < 3500
    assert f["speed.permissibleSpeed"] == pytest.approx(f["speed.speedFactorLimit"] / 22.5e-3, rel=1e-12)
    assert 35e3 < f["rating.staticLoad"] < 45e3


@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_overload_runaway_and_overspeed_end_with_a_warning_in_every_fmu(fmus, name):
    # The operating envelope in each FMU at its default (roller-level) model: six times the
    # default load (past maxLoad; the single-stage designs also past their static capacity,
    # tested elsewhere), no drive torque with the
    # load back-driving the mechanism from 5 mm before the backward end stop, and a user typing
    # 10000 (rpm) as rad/s. Each must end in a finished run with its warning logged (or in
    # fmi2Discard with a message naming the cause); each run sits in a child process with a
    # generous timeout, a guard against a hang rather than a speed test.
    md = read_model_description(fmus[name])
    start = {v.name: v.start for v in md.modelVariables}
    stop = float(md.defaultExperiment.stopTime)
    cases = [
        ({"load.force": 6 * float(start["load.force"])}, stop, ["maxLoad"]),
        ({"drive.torqueDriven": True, "drive.torqueCommand": 0.0, "stroke.startPosition": 0.005,
          "ramp.duration": 0.0}, 0.3, ["end stop reached at the backward end"]),
        ({"drive.speedCommand": 10000.0, "ramp.duration": 0.002}, 0.004,
         ["speed factor"] + ([] if name == "InvertedRollerScrew" else ["critical (whirling) speed"])),
    ]
    for values, t_end, expected in cases:
        r = run_logged(fmus[name], values, t_end, ["load.position", "drive.speed"], timeout=600)
        messages = [m for _, m in r["messages"]]
        discards = [m for c, m in r["messages"] if c == "logStatusDiscard"]
        if discards:
            assert r["time"] < t_end and "discarded" in discards[0], (name, values, discards)
        else:
            assert r["time"] == pytest.approx(t_end), (name, values, r["time"])
        for what in expected:
            assert sum(what in m for m in messages) == 1, (name, values, what, messages)
        assert all(math.isfinite(x) for x in r["final"].values()), (name, values, r["final"])


@pytest.mark.parametrize("name", ROLLER_SCREWS)
def test_mesh_order_amplitude_agrees_with_an_fft_of_the_output(fmus, name):
    # The FMU's transmission-error amplitude at the gear-mesh order (from every accepted step)
    # against an independent estimate: an FFT over the drive angle of the output series at the
    # default experiment's step (resampled on an even angle grid, mean and trend removed, Hann
    # window), read at the largest bin within half an order of the mesh order. The window's
    # leakage and the bin spacing make the two differ by a few per cent.
    md = read_model_description(fmus[name])
    start = {v.name: v.start for v in md.modelVariables}
    ramp = float(start["ramp.duration"])
    r = simulate_fmu(fmus[name], output_interval=float(md.defaultExperiment.stepSize),
                     output=["drive.angle", "transmissionError", "transmissionErrorMeshOrder", "meshOrder"])
    w = r["time"] >= ramp - 1e-12
    phi, te = r["drive.angle"][w], r["transmissionError"][w]
    grid = np.linspace(phi[0], phi[-1], len(phi))
    e = np.interp(grid, phi, te)
    e = e - np.polyval(np.polyfit(grid, e, 1), grid)
    hann = np.hanning(len(e))
    amp = 2 * np.abs(np.fft.rfft(e * hann)) / hann.sum()
    order = np.fft.rfftfreq(len(e), d=(grid[1] - grid[0]) / (2 * math.pi))
    k = float(r["meshOrder"][-1])
    near = np.abs(order - k) <= 0.5
    fft_peak = amp[near].max()
    fmu = float(r["transmissionErrorMeshOrder"][-1])
    assert fmu > 0 and fft_peak == pytest.approx(fmu, rel=0.15), (name, k, fmu, fft_peak)
