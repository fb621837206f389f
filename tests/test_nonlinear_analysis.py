"""Tests of nonlinear.analysis and nonlinear.cellmap against known answers: systems of
nonlinear.testsystems with analytic or published results (each test names its source), and the
GearPair FMU in regimes with analytic answers."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fmu-pack"))

from nonlinear import analysis as an  # noqa: E402
from nonlinear import cellmap as cm  # noqa: E402
from nonlinear.testsystems import DoubleWell, Duffing, LinearOscillator, LogisticMap  # noqa: E402


def linear_steady(zeta, F, Omega):
    """Analytic steady state of x'' + 2 zeta x' + x = F cos(Omega t) at phase 0: x = Re H,
    v = Re(i Omega H), H = F / (1 - Omega^2 + 2 i zeta Omega)."""
    H = F / complex(1.0 - Omega**2, 2.0 * zeta * Omega)
    return np.array([H.real, (1j * Omega * H).real]), abs(H)


# ---------------------------------------------------------------- largest Lyapunov exponent
@pytest.mark.parametrize("zeta", [0.1, 0.05])
def test_lyapunov_linear_oscillator_is_minus_zeta(zeta):
    # x'' + 2 zeta x' + x = F cos: eigenvalues -zeta +- i sqrt(1 - zeta^2), every exponent -zeta
    s = LinearOscillator(zeta=zeta, Omega=1.3)
    s.start()
    r = an.largest_lyapunov(s, periods=200, transient=20)
    assert r.per_time == pytest.approx(-zeta, rel=0.02)
    assert r.per_period == pytest.approx(-zeta * 2 * math.pi / 1.3, rel=0.02)
    # the cost is what the method says: 2 advances per interval plus the transient
    assert r.advance_calls == 20 + 2 * 200 == s.advance_calls
    assert r.starts == 200 and r.running.shape == (200,)


def test_lyapunov_logistic_map_is_ln2():
    # logistic map r = 4: exponent ln 2 per iteration (Ulam & von Neumann 1947); the finite-sample
    # statistical error over 20000 iterations is well under 1 % (measured 0.03 %)
    s = LogisticMap(r=4.0)
    s.start()
    r = an.largest_lyapunov(s, periods=20000, transient=10)
    assert r.per_time == pytest.approx(math.log(2.0), rel=0.01)


def test_lyapunov_ueda_published_value():
    # Ueda's x'' + 0.05 x' + x^3 = 7.5 cos t: largest exponent about 0.10 per unit time (Sprott,
    # Chaos and Time-Series Analysis 2003, the Ueda oscillator; a published RK4/Gram-Schmidt
    # computation gives 0.0999). Tolerance +-0.008 (8 %): finite-time estimates over 3000 periods from 4 initial
    # conditions/step sizes spread 0.099-0.103 here.
    s = Duffing()
    s.start(state=(3.0, 0.0))
    r = an.largest_lyapunov(s, periods=3000, transient=100)
    assert r.per_time == pytest.approx(0.100, abs=0.008)
    assert r.per_period == pytest.approx(r.per_time * 2 * math.pi)


# ---------------------------------------------------------------- period detection
@pytest.mark.parametrize("gamma,label", [(0.20, "P1"), (0.28, "P2"), (0.29, "P4"), (0.37, "P5"),
                                         (0.50, "chaotic"), (0.65, "P2")])
def test_detect_period_duffing_sequence(gamma, label):
    # x'' + 0.3 x' - x + x^3 = gamma cos(1.2 t): period 1, 2, 4, 5, chaos, 2 at these gamma
    # (Jordan & Smith, Nonlinear Ordinary Differential Equations, 4th ed. 2007, the chapter on
    # Poincare sequences and chaos)
    s = Duffing(delta=0.3, alpha=-1.0, beta=1.0, gamma=gamma, omega=1.2)
    s.start(state=(1.0, 0.0))
    p = an.poincare(s, transient=400, samples=128)
    assert p.advance_calls == 528
    assert an.detect_period(p.points, tol=1e-5).label == label


@pytest.mark.parametrize("r,label", [(3.2, "P2"), (3.5, "P4"), (3.83, "P3"), (4.0, "chaotic")])
def test_detect_period_logistic(r, label):
    # logistic map: period 2 for 3 < r < 1 + sqrt 6, period 4 up to 3.544, the period-3 window
    # from 1 + sqrt 8 = 3.8284, chaos at r = 4 (e.g. Strogatz, Nonlinear Dynamics and Chaos)
    s = LogisticMap(r=r)
    s.start()
    p = an.poincare(s, transient=1000, samples=256)
    assert an.detect_period(p.points).label == label


def test_detect_period_quasi_periodic_and_chaotic():
    # two incommensurate forcings (ratio the golden mean): the stroboscopic samples lie on an
    # ellipse, a closed curve -> quasi-periodic; Ueda's attractor -> chaotic
    s = LinearOscillator(F2=0.5, Omega2=1.3 * (1 + 5**0.5) / 2)
    s.start()
    q = an.detect_period(an.poincare(s, 300, 256).points)
    assert q.label == "quasi-periodic" and q.period is None
    u = Duffing()
    u.start()
    c = an.detect_period(an.poincare(u, 100, 256).points)
    assert c.label == "chaotic"
    assert c.line_fraction > 4 * q.line_fraction
    # a given exponent decides between the two: zero (an invariant circle of the map) -> QP,
    # positive -> chaotic (the spectra above are not consulted then)
    pts = an.poincare(s, 0, 256).points
    assert an.detect_period(pts, lyapunov=0.0).label == "quasi-periodic"
    assert an.detect_period(pts, lyapunov=0.5).label == "chaotic"


def test_detect_period_slow_convergence_with_exponent():
    # a lightly damped linear oscillator after a short transient: the samples still drift toward
    # the P1 point (not P1 to tol); its exponent -zeta < 0 says it is a periodic attractor
    zeta = 0.002
    s = LinearOscillator(zeta=zeta, Omega=1.3)
    s.start()
    p = an.poincare(s, transient=10, samples=100)
    assert an.detect_period(p.points, tol=1e-5).period is None
    r = an.detect_period(p.points, tol=1e-5, lyapunov=-zeta * s.period())
    assert r.label == "P1" and not r.converged


def test_detect_period_bad_input():
    with pytest.raises(ValueError, match="NaN"):
        an.detect_period(np.full((100, 2), np.nan))
    with pytest.raises(ValueError, match="samples"):
        an.detect_period(np.zeros((5, 2)))


# ---------------------------------------------------------------- sections, histories, spectra
def test_poincare_and_trajectory_linear_steady_state():
    zeta, F, Om = 0.1, 1.0, 1.3
    xs, amp = linear_steady(zeta, F, Om)
    s = LinearOscillator(zeta=zeta, F=F, Omega=Om)
    s.start()
    p = an.poincare(s, transient=200, samples=5)
    np.testing.assert_allclose(p.points, np.tile(xs, (5, 1)), atol=1e-6)
    # the phase-wrap section, started at phase 0.3 so that the section falls between steps:
    # linear interpolation error ~ h^2/8 |x''| ~ 2e-3 for 50 steps per period
    s.start(phase=0.3)
    q = an.poincare(s, transient=200, samples=5, method="phase", steps_per_period=50)
    np.testing.assert_allclose(q.points, np.tile(xs, (5, 1)), atol=5e-3)
    # time history over whole periods: the spectrum's line at order 1 has amplitude |H|
    s.start()
    s.advance(300 * s.period())
    tr = an.trajectory(s, periods=20, points_per_period=64)
    assert tr.states.shape == (20 * 64 + 1, 2) and tr.advance_calls == 20 * 64
    sp = an.spectrum(tr.states[:-1, 0], s.period() / 64, forcing_period=s.period())
    k = int(np.argmax(sp.amplitude))
    assert sp.order[k] == pytest.approx(1.0)
    assert sp.amplitude[k] == pytest.approx(amp, rel=1e-5)


def test_spectrum_amplitudes():
    # bin-centred sinusoids read their amplitude through a Hann window (Harris 1978)
    T, n = 2.0, 20 * 64
    t = np.arange(n) * (T / 64)
    w = 2 * np.pi / T
    sig = 0.5 + 3.0 * np.cos(2 * w * t) + 1.5 * np.sin(5 * w * t + 0.2)
    sp = an.spectrum(sig, T / 64, forcing_period=T)
    for order, a in ((0, 0.5), (2, 3.0), (5, 1.5)):
        k = int(np.argmin(np.abs(sp.order - order)))
        assert sp.amplitude[k] == pytest.approx(a, rel=1e-9)
    assert np.max(np.delete(sp.amplitude, [0, 1, 39, 40, 41, 99, 100, 101])) < 1e-9


# ---------------------------------------------------------------- simple cell mapping
def test_unravel_hand_example():
    # cells 0..5 and the sink 6: 0->1->2->1 (a period-2 group {1, 2}, 0 transient step 1),
    # 3->0 (step 2), 4->sink, 5->5 (a period-1 group)
    u = cm.unravel([1, 2, 1, 0, 6, 5, 6])
    assert u.group_period == [1, 2, 1]
    assert list(u.group) == [1, 1, 1, 1, 0, 2, 0]
    assert list(u.step) == [1, 0, 0, 2, 1, 0, 0]
    assert list(u.periodic) == [False, True, True, False, False, True, True]
    with pytest.raises(ValueError, match="sink"):
        cm.unravel([0, 1, 0])


def test_cell_map_double_well():
    # x'' + 0.25 x' - x + x^3 = 0: attractors (+-1, 0), basins symmetric under (x, v) -> (-x, -v)
    s = DoubleWell(delta=0.25, T=3.0)
    g = cm.Grid((-2, -2), (2, 2), (40, 40), phase=None)
    m = cm.cell_map(s, g, transient=30, samples=10)
    assert m.attractors.count == 2
    ends = sorted(tuple(np.round(a[-1], 3)) for a in m.attractors.samples[1:])
    np.testing.assert_allclose(ends, [(-1.0, 0.0), (1.0, 0.0)], atol=1e-3)
    a = m.attractor[: g.ncells]
    side = {k: np.sign(m.attractors.samples[k][-1][0]) for k in (1, 2)}
    sa = np.array([side.get(k, 0) for k in a])
    assert np.mean(sa == -sa[g.reflect(np.arange(g.ncells))]) >= 0.98
    c = g.centres(np.arange(g.ncells))
    for x0 in (1.0, -1.0):
        near = np.hypot(c[:, 0] - x0, c[:, 1]) < 0.3
        assert near.sum() >= 4 and np.all(sa[near] == x0)
    assert m.advance_calls == 1600 + (m.unravelled.ngroups - 1) * 40
    # against direct integration from 50 random cell centres (coarse-grid errors sit on the
    # basin boundaries: measured 96 % agreement on 100 cells)
    assert direct_agreement(s, g, m, 50, transient=30) >= 0.9


def test_refined_boundaries_double_well():
    # boundary cells cut 3 x 3: symmetric under the point reflection (labels swap), and closer to
    # direct integration on sub-cells of boundary cells than the coarse map (measured on 100
    # sub-cells: refined 98 %, coarse 87 %)
    s = DoubleWell(delta=0.25, T=3.0)
    g = cm.Grid((-2, -2), (2, 2), (40, 40), phase=None)
    m = cm.cell_map(s, g, transient=30, samples=10)
    r = cm.refine_boundaries(s, m, factor=3)
    L = r.labels
    assert r.unresolved == 0 and L.shape == (120, 120)
    assert np.mean(L == 3 - L[::-1, ::-1]) >= 0.98
    side = {k: np.sign(m.attractors.samples[k][-1][0]) for k in (1, 2)}
    ok_fine = ok_coarse = 0
    n = 60
    for c, ii, jj in refined_sample(r, m, n):
        s.start(state=(-2 + (ii + 0.5) * 4 / 120, -2 + (jj + 0.5) * 4 / 120))
        s.advance(90.0)
        end = np.sign(s.read()[0])
        ok_fine += side[L[jj, ii]] == end
        ok_coarse += side[m.attractor[c]] == end
    assert ok_fine / n >= 0.95 and ok_fine > ok_coarse


def refined_sample(r, m, n=60, seed=3, factor=3, width=40):
    """n random fine cells of the refinement's boundary cells: (coarse cell, fine i, fine j)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        c = rng.choice(r.boundary)
        i, j = c % width, c // width
        a, b = rng.integers(0, factor, 2)
        yield c, factor * i + a, factor * j + b


def direct_agreement(system, grid, m, n, transient, seed=1, parameters=None):
    """Fraction of n random cells whose cell-map attractor is the one a direct integration from
    the cell centre ends on (nearest attractor sample set after `transient` periods)."""
    cells = np.random.default_rng(seed).choice(grid.ncells, n, replace=False)
    ok = 0
    for c in cells:
        system.start(state=grid.centres([c])[0], time=grid.time, phase=grid.phase,
                     parameters=parameters)
        p = an.poincare(system, transient, 3).points
        d = [np.min(np.linalg.norm(a[:, None] - p[None], axis=2)) if len(a) else np.inf
             for a in m.attractors.samples[1:]]
        ok += int(m.attractor[c] == 1 + int(np.argmin(d)))
    return ok / n


def test_cell_map_linear_oscillator_one_attractor():
    xs, _ = linear_steady(0.1, 1.0, 1.3)
    s = LinearOscillator(zeta=0.1, F=1.0, Omega=1.3)
    g = cm.Grid((-3, -3), (3, 3), (30, 30), phase=0.0)
    m = cm.cell_map(s, g, transient=100, samples=10)
    assert m.attractors.count == 1 and m.attractors.labels[1] == "P1"
    np.testing.assert_allclose(m.attractors.samples[1][-1], xs, atol=1e-6)
    # every cell goes to the one attractor or leaves the box in one period (the sink)
    assert m.fractions[0] + m.fractions[1] == pytest.approx(1.0)
    assert m.fractions[1] > 0.9
    # integrating out-of-box images back into the box: every cell is in the one basin
    m2 = cm.cell_map(s, g, transient=100, samples=10, outside_periods=10)
    assert m2.attractors.count == 1 and m2.fractions[1] == 1.0


def test_images_in_chunks_equal_serial():
    s = DoubleWell(T=3.0)
    g = cm.Grid((-2, -2), (2, 2), (12, 12), phase=None)
    whole = cm.images(s, np.arange(g.ncells), g)
    parts = [cm.images(s, c, g) for c in np.array_split(np.arange(g.ncells)[::-1], 3)]
    np.testing.assert_array_equal(cm.assemble(parts, g), cm.assemble([whole], g))
    assert sum(p.advance_calls for p in parts) == g.ncells


def test_grid_bad_input():
    with pytest.raises(ValueError):
        cm.Grid((0, 0), (0, 1), (10, 10))
    g = cm.Grid((0, 0), (1, 1), (4, 4))
    assert list(g.locate([[0.1, 0.1], [np.nan, 0.5], [2.0, 0.5]])) == [0, g.sink, g.sink]


def test_plots_show_the_known_answers(tmp_path, monkeypatch):
    # Each figure must show the analysis results it is given, and these are systems with known
    # answers: what the figures hold (their lines and images, captured as they are saved) is
    # compared with them.
    from nonlinear import plots

    shown = {}
    save = plots._save

    def capture(fig, path):
        shown[Path(path).stem] = [([ln.get_xydata() for ln in ax.get_lines()],
                                   [im.get_array() for im in ax.get_images()]) for ax in fig.axes]
        return save(fig, path)

    monkeypatch.setattr(plots, "_save", capture)

    # The double well x'' + delta x' - x + x^3 = 0 is odd in (x, v): its stable foci (+-1, 0)
    # are the only attractors, and the basins of the box symmetric about the origin are images
    # of each other under (x, v) -> (-x, -v), half of the box each. (A transient of 30 mapping
    # periods: after 10 the samples still spiral in, 1e-4 from the foci, and are not found
    # periodic.)
    s = DoubleWell(T=3.0)
    m = cm.cell_map(s, cm.Grid((-2, -2), (2, 2), (10, 10), phase=None), transient=30, samples=10)
    rb = cm.refine_boundaries(s, m, factor=2, max_periods=5)
    # A linear oscillator started on its analytic steady state (linear_steady) stays on it.
    zeta, F, Om = 0.1, 1.0, 1.3
    xs, amp = linear_steady(zeta, F, Om)
    H = F / complex(1.0 - Om**2, 2.0 * zeta * Om)
    u = LinearOscillator(zeta=zeta, F=F, Omega=Om)
    u.start(state=tuple(xs))
    p = an.poincare(u, 5, 20)
    tr = an.trajectory(u, 2, 32)
    sp = an.spectrum(tr.states[:-1, 0], u.period() / 32, u.period())
    t_start = u.time
    r = an.largest_lyapunov(u, periods=5, transient=0)
    out = [plots.basins(m, tmp_path / "b.png"), plots.poincare_section(p, tmp_path / "p.png"),
           plots.basins(m, tmp_path / "br.png", refined=rb),
           plots.phase_portrait(tr, tmp_path / "pp.png", sections=p),
           plots.time_history(tr, tmp_path / "t.png", period=u.period()),
           plots.spectrum_plot(sp, tmp_path / "s.png"),
           plots.lyapunov_convergence(r, tmp_path / "l.png", reference=-zeta),
           plots.response_panels(tr, p, sp, tmp_path / "r.png", title="t", period=u.period())]
    for f in out:
        assert f.stat().st_size > 1000 and f.read_bytes()[:4] == b"\x89PNG"

    # Basins: two attractor markers at the foci, labelled P1, half the box each, the image
    # (attractor 1 or 2 per cell) its own mirror with the two swapped; the refined image too.
    (lines, images), = shown["b"]
    foci = sorted(tuple(np.round(ln[-1], 6)) for ln in lines if len(ln))
    assert foci == [(-1.0, 0.0), (1.0, 0.0)], foci
    assert m.attractors.labels[1:] == ["P1", "P1"]
    assert list(m.fractions) == [0.0, 0.5, 0.5]
    (a,) = images
    assert set(np.unique(a)) == {1, 2} and np.array_equal(a[::-1, ::-1], 3 - a)
    (_, (fine,)), = shown["br"]
    resolved = ~np.ma.getmaskarray(fine) & ~np.ma.getmaskarray(fine[::-1, ::-1])
    assert resolved.mean() > 0.9
    assert np.array_equal(np.asarray(fine)[::-1, ::-1][resolved], 3 - np.asarray(fine)[resolved])
    # Poincare section: every point on the analytic steady state (RK4, 200 steps a period:
    # measured 2e-8 off).
    (pts,), _ = shown["p"][0]
    np.testing.assert_allclose(pts, np.tile(xs, (20, 1)), atol=1e-6)
    # Time history: x(t) = Re(H exp(i Omega t)) at the plotted times (in periods from the start).
    (hist,), _ = shown["t"][0]
    t = tr.time[0] + hist[:, 0] * u.period()
    np.testing.assert_allclose(hist[:, 1], (H * np.exp(1j * Om * t)).real, atol=1e-6)
    # Phase portrait: the ellipse (x / |H|)^2 + (v / (Omega |H|))^2 = 1, the section on it.
    orbit, sections = shown["pp"][0][0]
    np.testing.assert_allclose((orbit[:, 0] / amp) ** 2 + (orbit[:, 1] / (Om * amp)) ** 2, 1.0,
                               atol=1e-6)
    np.testing.assert_allclose(sections, np.tile(xs, (20, 1)), atol=1e-6)
    # Spectrum: whole periods put the response on a bin, which the Hann window reads as its
    # amplitude |H| at order 1; the plotted peak.
    (spec,), _ = shown["s"][0]
    k = np.argmax(spec[:, 1])
    assert spec[k, 0] == pytest.approx(1.0) and spec[k, 1] == pytest.approx(amp, rel=1e-6)
    # Lyapunov: every exponent of the linear system is -zeta; over a finite time t the estimate
    # is off by at most ln(cond V) / t (V the eigenvectors: the perturbation's norm swings by
    # at most cond V about exp(-zeta t)); the plotted running estimate and the reference line.
    lam = complex(-zeta, math.sqrt(1.0 - zeta**2))
    bound = math.log(np.linalg.cond(np.array([[1.0, 1.0], [lam, lam.conjugate()]])))
    (running, zero, reference), _ = shown["l"][0]
    np.testing.assert_array_equal(running[:, 1], r.running)
    elapsed = running[-1, 0] - t_start
    assert elapsed == pytest.approx(5 * u.period())
    assert abs(running[-1, 1] + zeta) <= bound / elapsed, (running[-1], bound / elapsed)
    assert reference[0, 1] == -zeta and zero[0, 1] == 0.0


# ---------------------------------------------------------------- the GearPair FMU
GEARPAIR = dict(state=("x", "v"), initial=("x0", "v0"), phase_output="excitationPhase",
                phase_parameter="phase0", period="2*pi/frequencyRatio")


@pytest.fixture(scope="module")
def gearpair(fmus):
    if "GearPair" not in fmus:
        pytest.skip("no GearPair FMU in this build")
    from nonlinear.system import FmuSystem

    s = FmuSystem(fmus["GearPair"], **GEARPAIR)
    yield s
    s.close()


@pytest.mark.xdist_group("nonlinear_gearpair")
def test_gearpair_linear_regime_lyapunov_and_section(gearpair):
    # no backlash contact loss (x > 1 throughout) and eps = 0: x'' + 2 zeta x' + x - 1 = F_m +
    # F_h Omega^2 cos phi is linear: exponent -zeta exactly, steady state x = 1 + F_m + Re(A),
    # v = Re(i Omega A), A = F_h Omega^2 / (1 - Omega^2 + 2 i zeta Omega) at phase 0
    zeta, Fm, Fh, Om = 0.05, 1.0, 0.05, 1.3
    p = dict(dampingRatio=zeta, stiffnessVariation=0.0, meanForce=Fm, excitationForce=Fh,
             frequencyRatio=Om)
    s = gearpair
    s.start(state=(2.0, 0.0), phase=0.0, parameters=p)
    sec = an.poincare(s, transient=300, samples=4)
    A = Fh * Om**2 / complex(1 - Om**2, 2 * zeta * Om)
    np.testing.assert_allclose(sec.points, np.tile([1 + Fm + A.real, (1j * Om * A).real], (4, 1)),
                               atol=1e-7)
    tr = an.trajectory(s, 2, 64, names=("contactState",))
    assert tr.states[:, 0].min() > 1.5 and np.all(tr.extra[:, 0] == 1)
    r = an.largest_lyapunov(s, periods=150, transient=0)
    assert r.per_time == pytest.approx(-zeta, rel=0.02)
    assert r.advance_calls == 300 and r.starts == 150


@pytest.mark.xdist_group("nonlinear_gearpair")
@pytest.mark.parametrize("omega,label", [(1.0, "P1"), (1.8, "P2")])
def test_gearpair_period_detection(gearpair, omega, label):
    # default parameters (zeta 0.05, eps 0.2, F_m 0.1, F_h 0.1); found by a quick frequency scan
    # (three initial conditions each agree): P1 at Omega 1.0, P2 at Omega 1.8, both with impacts
    # (the backlash is entered: contactState 0 occurs), so the classification is of a nonlinear
    # response. The independent check of the label: the section repeats after k periods and the
    # section points of the two phases of a P2 are distinct.
    s = gearpair
    s.start(state=(1.1, 0.0), phase=0.0, parameters=dict(
        dampingRatio=0.05, stiffnessVariation=0.2, meanForce=0.1, excitationForce=0.1,
        frequencyRatio=omega))
    sec = an.poincare(s, transient=300, samples=48)
    r = an.detect_period(sec.points, tol=1e-5)
    assert r.label == label
    k = r.period
    np.testing.assert_allclose(sec.points[k:], sec.points[:-k], atol=1e-6)
    if k == 2:
        assert np.linalg.norm(sec.points[1] - sec.points[0]) > 1e-2
    tr = an.trajectory(s, 8, 64, names=("contactState",))
    assert np.any(tr.extra[:, 0] == 0)
    # over 8 periods (bins of 1/8 order; the Hann leakage of the DC and order-1 lines stays
    # within one bin): the spectrum of a P2 has a line at half the forcing frequency, a P1 none
    sp = an.spectrum(tr.states[:-1, 0], s.period() / 64, forcing_period=s.period())
    half = sp.amplitude[np.argmin(np.abs(sp.order - 0.5))]
    assert half > 1e-3 if k == 2 else half < 1e-6


@pytest.mark.xdist_group("nonlinear_gearpair")
def test_gearpair_cell_map_two_coexisting_attractors(gearpair):
    # default parameters at Omega = 0.7 (found by the frequency scan): a no-impact P1 (x > 1, drive
    # side contact all the time) coexists with an impacting P1 (enters the backlash). Independent
    # answers: the attractors from direct long integrations of the FMU, and the attractor that a
    # direct integration from a cell reaches (measured at 40 x 40: 88 % of 100 random cells agree
    # with the coarse map; on sub-cells of boundary cells 95 % with the x3 refinement vs 76 %
    # coarse).
    s = gearpair
    par = dict(dampingRatio=0.05, stiffnessVariation=0.2, meanForce=0.1, excitationForce=0.1,
               frequencyRatio=0.7)
    direct = []
    for ic in ((1.1, 0.0), (3.0, 0.0)):
        s.start(state=ic, phase=0.0, parameters=par)
        direct.append(an.poincare(s, 400, 2).points[-1])
        tr = an.trajectory(s, 1, 128, names=("contactState",))
        direct.append(set(np.unique(tr.extra[:, 0])))
    assert direct[1] == {1} and 0 in direct[3]
    g = cm.Grid((-0.5, -1.5), (3.0, 1.5), (40, 40), phase=0.0)
    m = cm.cell_map(s, g, parameters=par, transient=200, samples=16, outside_periods=20)
    assert m.attractors.count == 2 and m.attractors.labels[1:] == ["P1", "P1"]
    ends = [a[-1] for a in m.attractors.samples[1:]]
    for d in (direct[0], direct[2]):
        assert min(np.linalg.norm(e - d) for e in ends) < 1e-6
    assert m.fractions[0] == 0.0 and min(m.fractions[1:]) > 0.3
    assert direct_agreement(s, g, m, 100, transient=200, parameters=par) >= 0.8

    r = cm.refine_boundaries(s, m, factor=3, parameters=par)
    assert r.unresolved == 0
    ok_fine = ok_coarse = 0
    n = 60
    for c, ii, jj in refined_sample(r, m, n):
        s.start(state=g.lo + (np.array([ii, jj]) + 0.5) * g.h / 3, phase=0.0, parameters=par)
        q = an.poincare(s, 200, 3).points
        end = 1 + int(np.argmin([np.min(np.linalg.norm(A[:, None] - q[None], axis=2))
                                 for A in m.attractors.samples[1:]]))
        ok_fine += r.labels[jj, ii] == end
        ok_coarse += m.attractor[c] == end
    assert ok_fine / n >= 0.9 and ok_fine > ok_coarse


@pytest.mark.xdist_group("nonlinear_gearpair")
def test_gearpair_chaotic_exponent_matches_independent_integration(gearpair):
    # F_h = 0.2, Omega = 1.4 (others default): chaotic (found by the scan). The FMU's exponent
    # (Dormand-Prince with located transitions) against the same equation integrated by the
    # fixed-step RK4 of testsystems.GearPairModel: measured 0.083 (FMU, two initial conditions,
    # 2000 periods) and 0.084-0.086 (RK4, 1000 periods); tolerance 10 % for the finite-time spread
    from nonlinear.testsystems import GearPairModel

    par = dict(dampingRatio=0.05, stiffnessVariation=0.2, meanForce=0.1, excitationForce=0.2,
               frequencyRatio=1.4)
    s = gearpair
    s.start(state=(1.1, 0.0), phase=0.0, parameters=par)
    sec = an.poincare(s, transient=200, samples=256)
    L = an.largest_lyapunov(s, periods=2000, transient=0)
    m = GearPairModel(steps_per_period=256, **par)
    m.start(state=(1.1, 0.0))
    M = an.largest_lyapunov(m, periods=1000, transient=200)
    assert L.per_time > 0.05 and L.per_time == pytest.approx(M.per_time, rel=0.10)
    assert an.detect_period(sec.points, lyapunov=L.per_period).label == "chaotic"


@pytest.mark.xdist_group("nonlinear_gearpair")
def test_gearpair_lyapunov_refuses_unreadable_phase(fmus):
    if "GearPair" not in fmus:
        pytest.skip("no GearPair FMU in this build")
    from nonlinear.system import FmuSystem

    kw = dict(GEARPAIR, phase_output=None)
    s = FmuSystem(fmus["GearPair"], **kw)
    try:
        s.start(state=(1.1, 0.0), phase=0.0)
        with pytest.raises(ValueError, match="phase output"):
            an.largest_lyapunov(s, periods=2, transient=0)
    finally:
        s.close()
