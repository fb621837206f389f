//! The non-dimensional gear pair with backlash as a plant of its own (the `GearPair` FMU):
//! Kahraman and Singh's single-degree-of-freedom model (J. Sound Vib. 142, 1990), the reduced
//! form of seed 000's ring-gear / roller-gear subsystem, for nonlinear vibration studies
//! (bifurcation, Poincaré sections, Lyapunov exponents, basins):
//!
//! ```text
//! x'' + 2 zeta x' + (1 + eps cos phi) f(x) = F_m + F_h Omega^2 cos phi,    phi' = Omega,
//! f(x) = x - 1 (x > 1),  0 (|x| <= 1),  x + 1 (x < -1),
//! ```
//!
//! time tau = omega_n t, x the dynamic transmission error in half-backlashes. The excitation
//! phase phi is integrated (exactly: Omega is constant within a call), so a master that
//! changes `frequencyRatio` between calls (continuation in a bifurcation sweep) keeps the
//! phase continuous; from phase0 = 0 at tau = 0 with a constant Omega, phi = Omega tau.
//!
//! One call of [`GearPairSim::step`], in this order (the trajectory's `advance_switched`
//! drives it, the plant gives the segments, their guards and the switch):
//! 1. the contact state (drive flank, backlash, back flank) fixes the branch of f, so the
//!    equations are smooth within a segment;
//! 2. Dormand-Prince 5(4) integrates the segment until the contact state's switching function
//!    turns negative (DOPRI5's event location: the crossing of x = +-1 is
//!    bracketed on the step's continuous extension and the state there taken from a step of
//!    its own): the transition is located, not smeared over a step;
//! 3. the contact state switches and the next segment starts there, until the end time.

use crate::ode::codec;
use crate::ode::trajectory::Method;
use crate::ode::trajectory::{Switched, Trajectory};
use crate::ode::{Counters, Nominal, OdeSystem, StepFailure};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The gear pair's non-dimensional parameters (defaults: a point of the period-doubling
/// route studied in the documentation; every one may change between calls).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Damping ratio zeta = c_m / (2 m_e omega_n) \[-\].
    pub damping_ratio: f64,
    /// Relative amplitude eps of the mesh-stiffness variation, below 1 \[-\].
    pub stiffness_variation: f64,
    /// Mean force F_m = F_m,dim / (k_m b) \[-\].
    pub mean_force: f64,
    /// Amplitude F_h of the excitation F_h Omega^2 cos phi (a transmission-error excitation
    /// e(t) of amplitude F_h b: m_e e'' / (k_m b)) \[-\].
    pub excitation_force: f64,
    /// Excitation frequency Omega = omega_mesh / omega_n \[-\].
    pub frequency_ratio: f64,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            damping_ratio: 0.05,
            stiffness_variation: 0.2,
            mean_force: 0.1,
            excitation_force: 0.1,
            frequency_ratio: 1.0,
        }
    }
}

/// Which flanks touch: the branch of the backlash function f.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Contact {
    /// Back flanks, x < -1: f = x + 1.
    Back = -1,
    /// Inside the backlash, |x| <= 1: f = 0.
    Gap = 0,
    /// Drive flanks, x > 1: f = x - 1.
    Drive = 1,
}

impl Contact {
    /// The contact state of a displacement x \[half-backlashes\] (on a flank: the backlash).
    pub fn of(x: f64) -> Contact {
        if x > 1.0 {
            Contact::Drive
        } else if x < -1.0 {
            Contact::Back
        } else {
            Contact::Gap
        }
    }

    /// This branch of the backlash function f(x) (Kahraman and Singh 1990, eq. 2),
    /// continued past its surface.
    pub fn restoring(self, x: f64) -> f64 {
        match self {
            Contact::Back => x + 1.0,
            Contact::Gap => 0.0,
            Contact::Drive => x - 1.0,
        }
    }

    /// Switching function: positive while x stays in this state.
    fn guard_of(self, x: f64) -> f64 {
        match self {
            Contact::Back => -1.0 - x,
            Contact::Gap => (1.0 - x) * (1.0 + x),
            Contact::Drive => x - 1.0,
        }
    }

    /// The state entered when x leaves this one.
    fn next(self, x: f64) -> Contact {
        match self {
            Contact::Gap if x > 0.0 => Contact::Drive,
            Contact::Gap => Contact::Back,
            _ => Contact::Gap,
        }
    }
}

/// Impact regime of a steady response (Kahraman and Singh): no impact (x > 1 always), single-sided
/// (x dips below 1, never below -1), double-sided (x < -1 occurs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Regime {
    /// No impact: x > 1 throughout, the teeth stay in contact.
    NoImpact,
    /// Single-sided impact: x dips below 1 (contact lost), never below -1.
    SingleSided,
    /// Double-sided impact: x < -1 occurs (the back flanks hit).
    DoubleSided,
}

/// Impact regime of a steady response from its smallest displacement `min_x` \[half-backlashes\].
pub fn regime(min_x: f64) -> Regime {
    if min_x > 1.0 {
        Regime::NoImpact
    } else if min_x >= -1.0 {
        Regime::SingleSided
    } else {
        Regime::DoubleSided
    }
}

/// The equations of one segment: y = (x, x'), phi = phase + Omega (tau - tau0).
struct Segment<'a> {
    p: &'a Parameters,
    contact: Contact,
    tau0: f64,
    phase: f64,
}

impl OdeSystem for Segment<'_> {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, tau: f64, y: &[f64], dy: &mut [f64]) {
        let p = self.p;
        let w = p.frequency_ratio;
        let c = (self.phase + w * (tau - self.tau0)).cos();
        dy[0] = y[1];
        // Kahraman and Singh 1990, eq. 3 (non-dimensional).
        dy[1] = p.mean_force + p.excitation_force * w * w * c
            - 2.0 * p.damping_ratio * y[1]
            - (1.0 + p.stiffness_variation * c) * self.contact.restoring(y[0]);
    }
}

impl Nominal for Segment<'_> {
    fn nominal(&self, _i: usize) -> f64 {
        // Half-backlashes and their rate: order one.
        1.0
    }
}

/// Error control and limits of the gear pair's integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Relative tolerance (absolute: the same, the states being of order one) \[-\].
    pub relative_tolerance: f64,
    /// Largest step, a fraction of the shorter of the natural and the forcing period, so
    /// that no transition in and out within one step goes unseen \[-\].
    pub max_step_fraction: f64,
    /// Steps (accepted plus rejected) and located transitions per call \[-\].
    pub max_steps: u64,
    /// Wall-clock limit per call \[s\] (0: none).
    pub max_wall_time: f64,
}

impl Settings {
    /// The integrator's settings for a shortest period `shortest` \[-\]: no step floor but
    /// where the time rounds.
    fn integrator(&self, shortest: f64) -> crate::ode::Settings {
        crate::ode::Settings {
            relative_tolerance: self.relative_tolerance,
            max_step: self.max_step_fraction * shortest,
            fixed_step: 0.0,
            min_step: 0.0,
            max_steps: self.max_steps,
            max_wall_time: self.max_wall_time,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            relative_tolerance: 1e-10,
            max_step_fraction: 1.0 / 16.0,
            max_steps: 1_000_000,
            max_wall_time: 20.0,
        }
    }
}

/// The gear pair's state: time tau and y = (x, x') in its trajectory (with the integrator),
/// the excitation phase and the contact state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GearPairSim {
    traj: Trajectory,
    /// Excitation phase phi modulo 2 pi \[rad\].
    pub phase: f64,
    /// Which flanks touch.
    pub contact: Contact,
    /// Transitions located since the start \[-\].
    pub events: u64,
}

/// The gear pair over one call, as a piecewise-smooth plant: the contact state fixes the
/// segment's branch of f, and the phase runs from `phase` at `tau0`.
struct Segments<'a> {
    p: &'a Parameters,
    contact: Contact,
    events: u64,
    tau0: f64,
    phase: f64,
}

impl Switched for Segments<'_> {
    type Segment<'b>
        = Segment<'b>
    where
        Self: 'b;
    fn segment(&self) -> Segment<'_> {
        Segment {
            p: self.p,
            contact: self.contact,
            tau0: self.tau0,
            phase: self.phase,
        }
    }
    fn guard(&self, _t: f64, y: &[f64]) -> f64 {
        self.contact.guard_of(y[0])
    }
    fn switch(&mut self, _t: f64, y: &[f64]) {
        self.contact = self.contact.next(y[0]);
        self.events += 1;
    }
}

impl GearPairSim {
    /// At rest or moving: state (x0, v0) and phase phase0 at time tau0.
    pub fn new(tau0: f64, x0: f64, v0: f64, phase0: f64) -> GearPairSim {
        let mut traj = Trajectory::new(2, Method::Dopri5, Settings::default().integrator(1.0));
        traj.restart(tau0);
        traj.state_mut().copy_from_slice(&[x0, v0]);
        GearPairSim {
            traj,
            phase: phase0.rem_euclid(TAU),
            contact: Contact::of(x0),
            events: 0,
        }
    }

    /// Time tau \[-\].
    pub fn time(&self) -> f64 {
        self.traj.time()
    }

    /// Displacement x \[half-backlashes\].
    pub fn x(&self) -> f64 {
        self.traj.state()[0]
    }

    /// Rate x' = dx/dtau \[half-backlashes\].
    pub fn v(&self) -> f64 {
        self.traj.state()[1]
    }

    /// Integrator counters since the start (steps, rejections, evaluations).
    pub fn counters(&self) -> Counters {
        self.traj.counters().0
    }

    /// Mesh force (1 + eps cos phi) f(x), in units of k_m b \[-\].
    pub fn mesh_force(&self, p: &Parameters) -> f64 {
        (1.0 + p.stiffness_variation * self.phase.cos()) * self.contact.restoring(self.x())
    }

    /// Advances to `t_end` (see the module's step order). On failure the state is the last
    /// good one, at the failure's `last_good_time`.
    pub fn step(&mut self, p: &Parameters, s: &Settings, t_end: f64) -> Result<(), StepFailure> {
        let w = p.frequency_ratio;
        let (tau0, phase0) = (self.time(), self.phase);
        let shortest = TAU / w.max(1.0);
        self.traj.set_settings(s.integrator(shortest));
        let mut plant = Segments {
            p,
            contact: self.contact,
            events: self.events,
            tau0,
            phase: phase0,
        };
        let result = self.traj.advance_switched(&mut plant, t_end).map(|_| ());
        (self.contact, self.events) = (plant.contact, plant.events);
        self.phase = (phase0 + w * (self.time() - tau0)).rem_euclid(TAU);
        result
    }

    /// Appends the state (the codec's format: the trajectory, phase, contact, events).
    pub fn save(&self, out: &mut Vec<u8>) {
        codec::put(out, self);
    }

    /// A state written by [`GearPairSim::save`], checked: the trajectory's dimension and
    /// step control, a phase in \[0, 2 pi) (the contact state is checked by the codec).
    pub fn load(bytes: &mut &[u8]) -> Result<GearPairSim, String> {
        let saved: GearPairSim = codec::take(bytes)?;
        let mut sim = GearPairSim::new(0.0, 0.0, 0.0, 0.0);
        sim.traj.restore(saved.traj)?;
        if !(0.0..TAU).contains(&saved.phase) {
            return Err("gear pair state holds invalid values".into());
        }
        (sim.phase, sim.contact, sim.events) = (saved.phase, saved.contact, saved.events);
        Ok(sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::FailureCause;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn run(p: &Parameters, sim: &mut GearPairSim, t_end: f64, dt: f64) {
        let s = Settings::default();
        let n = ((t_end - sim.time()) / dt).round() as usize;
        let t0 = sim.time();
        for k in 1..=n {
            sim.step(p, &s, t0 + k as f64 * dt).unwrap();
        }
    }

    /// `error(settings)` at relative tolerances 1e-8, 1e-10 and 1e-12, printed: each a tenth
    /// of the one before at least (convergence as the tolerance tightens).
    fn at_tolerances(what: &str, error: impl Fn(&Settings) -> f64) -> [f64; 3] {
        let d = [1e-8, 1e-10, 1e-12].map(|rtol| {
            error(&Settings {
                relative_tolerance: rtol,
                ..Settings::default()
            })
        });
        eprintln!("{what} at rtol 1e-8, 1e-10, 1e-12: {d:?}");
        assert!(d[1] < d[0] / 10.0 && d[2] < d[1] / 10.0, "{what}: {d:?}");
        d
    }

    /// Free flight across the backlash and a half-sine on each flank, all in closed form
    /// (no damping, no forcing): x(0) = 0, v = 0.5 reaches x = 1 at tau = 2, stays in contact
    /// for pi (x - 1 = 0.5 sin(tau - 2)), flies back over 2 half-backlashes in 4, and so on.
    #[test]
    fn transitions_are_located_to_the_integration_tolerance() {
        let p = Parameters {
            damping_ratio: 0.0,
            stiffness_variation: 0.0,
            mean_force: 0.0,
            excitation_force: 0.0,
            frequency_ratio: 1.0,
        };
        let exact = |tau: f64| -> (f64, f64) {
            // One cycle: flight 0 -> 1 (2), contact (pi), flight 1 -> -1 (4), contact (pi),
            // flight -1 -> 0 (2).
            let cycle = 8.0 + 2.0 * PI;
            let t = tau.rem_euclid(cycle);
            if t < 2.0 {
                (0.5 * t, 0.5)
            } else if t < 2.0 + PI {
                (1.0 + 0.5 * (t - 2.0).sin(), 0.5 * (t - 2.0).cos())
            } else if t < 6.0 + PI {
                (1.0 - 0.5 * (t - 2.0 - PI), -0.5)
            } else if t < 6.0 + 2.0 * PI {
                (
                    -1.0 - 0.5 * (t - 6.0 - PI).sin(),
                    -0.5 * (t - 6.0 - PI).cos(),
                )
            } else {
                (-1.0 + 0.5 * (t - 6.0 - 2.0 * PI), 0.5)
            }
        };
        let d = at_tolerances("largest deviation from the closed form", |s| {
            let mut sim = GearPairSim::new(0.0, 0.0, 0.5, 0.0);
            let mut worst: f64 = 0.0;
            for k in 1..=200 {
                let t = k as f64 * 0.7;
                sim.step(&p, s, t).unwrap();
                let (x, v) = exact(t);
                worst = worst.max((sim.x() - x).abs()).max((sim.v() - v).abs());
            }
            // 140 time units: 9 cycles of 4 transitions, and 3 of the tenth, all located.
            assert_eq!(sim.events, 39, "{}", sim.events);
            worst
        });
        assert!(d[2] < 1e-9, "{d:?}");
    }

    /// Energy of the undamped, unforced pair is conserved across any number of transitions:
    /// a smeared transition (a step that straddles x = 1 with the wrong branch) leaks energy.
    #[test]
    fn energy_is_conserved_through_many_impacts() {
        let p = Parameters {
            damping_ratio: 0.0,
            stiffness_variation: 0.0,
            mean_force: 0.1,
            excitation_force: 0.0,
            frequency_ratio: 0.7,
        };
        // E = v^2/2 + V(x) - F_m x, V = (x - 1)^2/2 (x > 1), (x + 1)^2/2 (x < -1), 0 between.
        let energy = |s: &GearPairSim| {
            let f = Contact::of(s.x()).restoring(s.x());
            0.5 * s.v() * s.v() + 0.5 * f * f - p.mean_force * s.x()
        };
        // A smeared transition leaks O(step x penetration) per impact; a located one leaves
        // the integration error, which falls with the tolerance.
        let d = at_tolerances("relative energy drift over 2000 time units", |s| {
            let mut sim = GearPairSim::new(0.0, 2.0, 0.0, 0.0);
            let e0 = energy(&sim);
            for k in 1..=2000 {
                sim.step(&p, s, k as f64).unwrap();
            }
            assert!(sim.events > 200, "{}", sim.events);
            (energy(&sim) - e0).abs() / e0.abs()
        });
        assert!(d[1] < 1e-6, "{d:?}");
    }

    /// Always in mesh (large mean force, eps = 0): a linear oscillator whose steady response
    /// is known in closed form: x = 1 + F_m + A cos(Omega tau - theta).
    #[test]
    fn the_linear_regime_matches_the_closed_form_steady_state() {
        let p = Parameters {
            damping_ratio: 0.1,
            stiffness_variation: 0.0,
            mean_force: 2.0,
            excitation_force: 0.3,
            frequency_ratio: 0.8,
        };
        let w = p.frequency_ratio;
        let (re, im) = (1.0 - w * w, 2.0 * p.damping_ratio * w);
        let amp = p.excitation_force * w * w / (re * re + im * im).sqrt();
        let lag = im.atan2(re);
        let mut sim = GearPairSim::new(0.0, 3.0, 0.0, 0.0);
        // Transient decays as exp(-zeta tau): 300 units leave e^-30.
        run(&p, &mut sim, 300.0, 0.5);
        let mut worst: f64 = 0.0;
        for k in 1..=40 {
            let t = 300.0 + 0.25 * k as f64;
            sim.step(&p, &Settings::default(), t).unwrap();
            let x = 1.0 + p.mean_force + amp * (w * t - lag).cos();
            worst = worst.max((sim.x() - x).abs());
        }
        assert_eq!(sim.events, 0);
        assert!(worst < 1e-9, "{worst:e}");
        assert_relative_eq!(sim.phase, (w * sim.time()).rem_euclid(TAU), epsilon = 1e-9);
    }

    /// The phase stays continuous when Omega changes between calls, and the state round trip
    /// reproduces a run bit for bit.
    #[test]
    fn frequency_changes_keep_the_phase_and_a_restore_is_exact() {
        let p = Parameters::default();
        let mut sim = GearPairSim::new(0.0, 1.0, 0.0, 0.0);
        run(&p, &mut sim, 10.0, 0.5);
        let phase = sim.phase;
        let q = Parameters {
            frequency_ratio: 1.3,
            ..p
        };
        sim.step(&q, &Settings::default(), 10.0 + TAU / 1.3)
            .unwrap();
        assert!((sim.phase - phase).abs() < 1e-12, "{} {}", sim.phase, phase);
        let mut bytes = Vec::new();
        sim.save(&mut bytes);
        // The contact and the event count (a varint) end the state.
        let mut tail = Vec::new();
        codec::put(&mut tail, &(sim.contact, sim.events));
        assert!(bytes.ends_with(&tail));
        let mut b = &bytes[..];
        let mut copy = GearPairSim::load(&mut b).unwrap();
        assert!(b.is_empty());
        let t = sim.time() + 50.0;
        sim.step(&q, &Settings::default(), t).unwrap();
        copy.step(&q, &Settings::default(), t).unwrap();
        assert_eq!(
            (sim.x().to_bits(), sim.v().to_bits()),
            (copy.x().to_bits(), copy.v().to_bits())
        );
        assert_eq!(sim.counters(), copy.counters());
        // Truncated or invalid states are refused.
        for cut in 0..bytes.len() {
            assert!(GearPairSim::load(&mut &bytes[..cut]).is_err());
        }
        let mut bad = bytes.clone();
        let contact = bytes.len() - tail.len(); // the contact's variant, one byte (0 to 2)
        bad[contact] = 7;
        assert!(GearPairSim::load(&mut &bad[..]).is_err());
    }

    /// The work limit ends a call in bounded work with the last good state kept.
    #[test]
    fn the_work_limit_ends_a_call() {
        let p = Parameters::default();
        let mut sim = GearPairSim::new(0.0, 0.0, 0.0, 0.0);
        let s = Settings {
            max_steps: 50,
            ..Settings::default()
        };
        let e = sim.step(&p, &s, 1e4).unwrap_err();
        assert!(
            matches!(e.cause, FailureCause::WorkLimit { .. }),
            "{:?}",
            e.cause
        );
        assert!(sim.time() < 1e4 && sim.time() == e.last_good_time);
        assert!(sim.x().is_finite() && sim.v().is_finite());
    }

    /// The smallest x over the last fifth of 50 forcing periods, from x = 1 + F_m at rest.
    fn min_after_transient(p: &Parameters) -> f64 {
        let period = TAU / p.frequency_ratio;
        let mut sim = GearPairSim::new(0.0, p.mean_force + 1.0, 0.0, 0.0);
        let mut min = f64::MAX;
        for k in 0..400 {
            sim.step(p, &Settings::default(), (k + 1) as f64 * period / 8.0)
                .unwrap();
            if k >= 320 {
                min = min.min(sim.x());
            }
        }
        min
    }

    /// Kahraman and Singh's three regimes: no impact under a static load (x settles at
    /// 1 + F_m / (1 + eps cos) ~ 1.1), contact loss and then back-flank impacts as the
    /// alternating excitation near resonance grows.
    #[test]
    fn the_three_impact_regimes() {
        let base = Parameters {
            damping_ratio: 0.05,
            stiffness_variation: 0.2,
            mean_force: 0.1,
            excitation_force: 0.0,
            frequency_ratio: 0.5,
        };
        assert_eq!(regime(min_after_transient(&base)), Regime::NoImpact);
        let single = Parameters {
            excitation_force: 0.1,
            frequency_ratio: 0.9,
            ..base
        };
        let double = Parameters {
            excitation_force: 1.0,
            frequency_ratio: 0.9,
            ..base
        };
        let (m1, m2) = (min_after_transient(&single), min_after_transient(&double));
        assert_ne!(regime(m1), Regime::NoImpact, "min {m1}");
        assert_eq!(regime(m2), Regime::DoubleSided, "min {m2}");
    }
}
