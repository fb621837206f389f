"""Seed 002's case matrix (Table 4) on the InvertedRollerScrew FMU: the claims of the paper
that a rigid-kinematics, elastic-thread model must reproduce whatever its vibration content.

The seven cases run once (module fixture, about 3 s in all at the full resolution of
fmu-pack/case_matrix.py: 1e-5 s x 1200/rpm, 10000 points in each steady window). The paper's
TE trends with speed and load are deliberately not asserted: case_matrix.md reports whether
the model reproduces them.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu-pack"))
import case_matrix as cm  # noqa: E402


# One worker runs the module, so the cases run once under pytest-xdist too.
pytestmark = pytest.mark.xdist_group("case_matrix")


@pytest.fixture(scope="module")
def cases(fmus):
    return cm.run_cases(fmus["InvertedRollerScrew"])


def test_matrix_is_table_4(cases):
    assert [(c["rpm"], c["load_N"]) for c in cases] == cm.CASES
    for c in cases:
        # at least 2000 communication points in the steady window of every case
        assert c["window_points"] >= 2000
        assert c["ramp_s"] == pytest.approx(4 * math.pi / (c["rpm"] * 2 * math.pi / 60))


def test_kinematics_within_2_percent_of_theory(cases):
    for c in cases:
        for key in ("orbit", "spin", "v"):
            assert abs(c[key + "_err"]) < 0.02, (c["rpm"], c["load_N"], key, c[key], c[key + "_theory"])


def test_thread_forces_linear_in_load(cases):
    series = cm.load_series(cases)
    for key in ("F_rs", "F_rn"):
        f = [c[key] for c in series]
        assert f[-1] / f[0] == pytest.approx(4.0, abs=0.4), (key, f)
        slope = f[-1] / cm.LOADS[-1]
        for fi, load in zip(f[1:3], cm.LOADS[1:3]):
            assert fi == pytest.approx(slope * load, rel=0.1), (key, load, fi)


def test_thread_forces_follow_the_flank_statics(cases):
    # Seed 002 has the nut side 6 % above the screw side (3846 / 3625 N); ours differs, and
    # case_matrix.md says so. What our physics must give: the loaded flanks of the two sides
    # are parallel, so with 45 deg flanks they carry the same normal force (to the helix
    # angles' cos(lambda)), and the nut flank's friction, which lies in that flank, is taken
    # by the screw side's back flank (fmu-pack/doc/physics.md, Thread contact kinematics).
    for c in cases:
        key = (c["rpm"], c["load_N"])
        loaded_s, loaded_n = c["F_rs"] - c["F_rs_back"], c["F_rn"] - c["F_rn_back"]
        assert loaded_n == pytest.approx(loaded_s, rel=1e-2), key
        assert c["F_rs_back"] == pytest.approx(c["f_rn"], rel=5e-2), key
        assert c["F_rn_back"] < 1e-3 * loaded_n, key


def test_energy_balance(cases):
    for c in cases:
        assert c["drive_work_J"] > 0
        assert abs(c["energy_residual_J"]) < 1e-4 * c["drive_work_J"], (c["rpm"], c["load_N"], c["energy_residual_J"])


# ---- closed forms the roller level must reproduce, computed here from the FMU's parameters ----

@pytest.fixture(scope="module")
def params(fmus):
    """The InvertedRollerScrew's parameter start values (SI), which every case keeps but the
    speed, the load and the ramp."""
    md = read_model_description(fmus["InvertedRollerScrew"])
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None and v.type in ("Real", "Integer"):
            out[v.name] = float(v.start)
        elif v.causality == "parameter" and v.type == "Boolean":
            out[v.name] = v.start == "true"
    return out


def _elliptic(m):
    """Complete elliptic integrals K(m), E(m) by the arithmetic-geometric mean (Abramowitz and
    Stegun 17.6)."""
    a, b, s, pw = 1.0, math.sqrt(1.0 - m), 0.5 * m, 0.5
    for _ in range(40):
        c = 0.5 * (a - b)
        a, b = 0.5 * (a + b), math.sqrt(a * b)
        pw *= 2.0
        s += pw * c * c
    k = math.pi / (2.0 * a)
    return k, k * (1.0 - s)


def _spin_radius(sum_rho, f_rho, e_prime, q):
    """Radius of the circular patch with the pure-spin friction moment of the Hertz ellipse under
    normal load q (Harris: a = a* (3 q / (E' sum_rho))^(1/3), a* = (2 kappa^2 E / pi)^(1/3),
    kappa from F(rho) = [(kappa^2 + 1) E - 2 K] / [(kappa^2 - 1) E]). Integrating mu p r over
    the ellipse gives M = (3/8) mu q a E(e), the circle's (3 pi / 16) mu q a_eq: a_eq = 2 E a / pi."""
    def f_of(kappa):
        k, e = _elliptic(1.0 - 1.0 / kappa ** 2)
        return ((kappa ** 2 + 1) * e - 2 * k) / ((kappa ** 2 - 1) * e)
    lo, hi = 1.0 + 1e-9, 50.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f_of(mid) < f_rho else (lo, mid)
    kappa = 0.5 * (lo + hi)
    _, e = _elliptic(1.0 - 1.0 / kappa ** 2)
    a = (2 * kappa ** 2 * e / math.pi) ** (1 / 3) * (3 * q / (e_prime * sum_rho)) ** (1 / 3)
    return 2 * e * a / math.pi


def _slide_and_spin(kappa, nt=120, nf=240):
    """(phi_F, phi_M) of Coulomb friction over a circular Hertz patch sliding at v and spinning
    at w (Johnson, Contact Mechanics 1985, 8.2; kappa = |w| a / |v|): force mu N phi_F against
    the slip, moment mu N a phi_M. Midpoint rule over the unit disk with r = sin t."""
    s = kappa / (1.0 + kappa)
    t = (np.arange(nt) + 0.5) * (0.5 * math.pi / nt)
    ph = (np.arange(nf) + 0.5) * (2 * math.pi / nf)
    t, ph = np.meshgrid(t, ph, indexing="ij")
    r, w = np.sin(t), np.sin(t) * np.cos(t) ** 2
    x, y = r * np.cos(ph), r * np.sin(ph)
    sx, sy = (1 - s) - s * y, s * x
    slip = np.hypot(sx, sy)
    scale = 3 / (2 * math.pi) * (0.5 * math.pi / nt) * (2 * math.pi / nf)
    return float(np.sum(w * sx / slip) * scale), float(np.sum(w * (x * sy - y * sx) / slip) * scale)


def closed_form_efficiency(p, omega, load):
    """Forward efficiency of the inverted PRSM from the flank kinematics and the statics of one
    roller (fmu-pack/doc/physics.md, Efficiency), written from the parameters apart from
    physics::efficiency. The nut side slides along its flank at v / sin(beta) (v the screw
    speed), the screw side rolls; both spin about their contact normals at the relative rotation
    of roller and member times cos(beta). Forward: sliding side N_sl = N_0 / (1 - mu phi_F
    tan(beta)), N_0 = F / (n cos(beta) cos(lambda)); its friction f = mu phi_F N_sl is taken by
    the rolling side's back flank f / sin(2 beta), whose loaded flank carries N_0 + f / sin(2 beta).
    Each flank dissipates mu N (|v_t| phi_F + a |w_n| phi_M), its load shared evenly by the
    engaged threads (one Hertz patch each); eta = F v / (F v + losses)."""
    mu, beta, pitch = p["dynamics.dynamicFriction"], p["flankAngle"], p["pitch"]
    ds, dr = p["screwPitchDiameter"], p["rollerPitchDiameter"]
    dn = ds + 2 * dr
    rs, rr, rn = ds / 2, dr / 2, dn / 2
    n, threads = p["rollerCount"], p["engagedThreads"]
    e_prime = p["material.youngsModulus"] / (1 - p["material.poissonRatio"] ** 2)
    v = omega * p["nutStarts"] * pitch / (2 * math.pi)
    # Inverted kinematics (seeds 001/002): orbit (k_m + 2) / (2 (k_m + 1)) of the nut speed; the
    # roller rolls on the screw, which does not turn: absolute spin orbit (r_s + r_r) / r_r.
    km = ds / dr
    orbit = (km + 2) / (2 * (km + 1)) * omega
    spin = orbit * (rs + rr) / rr
    side = {
        # (slip, spin about the normal, curvature sum, F(rho), cos(beta) cos(lambda))
        "screw": (0.0, abs(spin) * math.cos(beta), math.sin(beta) * (2 / rr + 1 / rs),
                  rr / (2 * rs + rr),
                  math.cos(beta) * math.cos(math.atan(p["screwStarts"] * pitch / (math.pi * ds)))),
        "nut": (v / math.sin(beta), abs(spin - omega) * math.cos(beta),
                math.sin(beta) * (2 / rr - 1 / rn), rr / (2 * rn - rr),
                math.cos(beta) * math.cos(math.atan(p["nutStarts"] * pitch / (math.pi * dn)))),
    }

    def flank(name, normal):
        slip, w, sum_rho, f_rho, _ = side[name]
        a = _spin_radius(sum_rho, f_rho, e_prime, normal / threads)
        phi_f, phi_m = (0.0, 3 * math.pi / 16) if slip == 0 else _slide_and_spin(w * a / slip)
        return phi_f, n * mu * normal * (slip * phi_f + a * w * phi_m)

    n0 = {k: load / (n * side[k][4]) for k in side}
    n_sl = n0["nut"]
    for _ in range(20):
        n_sl = n0["nut"] / (1 - mu * flank("nut", n_sl)[0] * math.tan(beta))
    phi_f, loss = flank("nut", n_sl)
    back = mu * phi_f * n_sl / math.sin(2 * beta)
    loss += flank("screw", n0["screw"] + back)[1] + flank("screw", back)[1]
    return load * v / (load * v + loss)


def test_efficiency_is_the_closed_form_of_the_flank_kinematics(cases, params):
    # The roller level's efficiency (load work over drive work in the steady window) against
    # the closed form above. What the closed form leaves out: the creep law's rolling reduction
    # of the sliding traction (raises the efficiency), the gears, journals and washers, the
    # vibration, the uneven share of the threads (the spin moment of a patch grows as Q^(4/3):
    # lowers it). Measured: within 8e-4 in all seven cases (0.7849 against 0.7856 at the
    # baseline), so 2e-3. A friction, spin or statics defect moves it by more: without the spin
    # the closed form gives 0.819, with mu doubled 0.615.
    for c in cases:
        eta = closed_form_efficiency(params, c["omega_n"], c["load_N"])
        assert c["efficiency"] == pytest.approx(eta, abs=2e-3), (c["rpm"], c["load_N"], c["efficiency"], eta)


def test_te_peak_to_peak_is_the_member_stretch_over_the_travel(cases, params):
    # With perfect geometry and a constant load the threads' deflection is steady; what moves
    # the screw against its rigid position across the window is the nut body between its
    # bearing and the engagement, a bar E A / L(x) whose free length L grows with the travel
    # (fmu-pack/doc/physics.md, Member compliance): TE changes by F / (E A) per metre of travel,
    # A the nut body between its root and outer diameters. The window is two nut revolutions
    # at constant speed: travel 2 n_n P. The vibration of the contacts and the mesh rides on
    # that drift: its peak to peak after a cubic fit (te_osc_p2p_um) is at most 2 % of it in
    # these cases, so 2.5 %; a section from the pitch diameter instead of the root is 5 % off,
    # no member compliance 98 %.
    assert params["memberCompliance"]
    hf = params["dedendumRatio"] * params["pitch"]
    dn = params["screwPitchDiameter"] + 2 * params["rollerPitchDiameter"]
    area = math.pi / 4 * (params["nutOuterDiameter"] ** 2 - (dn + 2 * hf) ** 2)
    travel = 2 * params["nutStarts"] * params["pitch"]
    for c in cases:
        expected_um = c["load_N"] / (params["material.youngsModulus"] * area) * travel * 1e6
        for key in ("te_p2p_um", "te_fmu_p2p_um"):
            assert c[key] == pytest.approx(expected_um, rel=2.5e-2), (c["rpm"], c["load_N"], key, c[key], expected_um)
