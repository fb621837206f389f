//! The physical scale of a roller screw run: bounds on its state that no physical run
//! reaches, checked on the state of every step before the integrator accepts it
//! (the equations' `physical` check in the stepping loops). A fixed step beyond its stability limit grows the
//! state by orders of magnitude per step long before it turns non-finite (RK4 at its default
//! step at roller level had the screw at -7.6e29 m when it did); such a step is refused at
//! the first state beyond these bounds, and the run keeps the last physical one.
//!
//! The bounds, each far beyond any physical run (fmu-pack/doc/physics.md, Physical scale):
//! - each stage's deflection u_i = x_(i-1) + L_i phi / (2 pi) - x_i (the thread approach with
//!   the member's stretch): at most two leads plus the lead and pitch errors plus the member's
//!   stretch under the pressure-limit load (a thread's approach cannot exceed its depth, a
//!   fraction of the pitch; threads that slipped a whole lead against each other have passed
//!   a turn of the thread);
//! - the translating member within its stroke with a margin of the stroke's length at each
//!   end (the nut would have run off the screw);
//! - the drive speed, and at roller level each roller's orbit and spin rates and the cages'
//!   speeds, within [`SPEED_MARGIN`] times the larger of the screw's critical (whirling)
//!   speed and the commanded speed, times the rollers' kinematic ratio;
//! - at roller level each roller's radial float within a pitch (the roller would have left
//!   the threads it sits in) and its skew and tilt within [`MAX_TILT`].

use crate::ode::{Nominal, OdeSystem, Unphysical};
use crate::roller_screw::plant::{x, Held, MAX_STAGES, OMEGA, PHI};
use crate::roller_screw::rollers::{body, roller, Layout, Stage};
use std::f64::consts::PI;

/// Drive speeds up to this multiple of the larger of the critical speed and the commanded
/// speed are physical scale \[-\]: a screw at ten times its whirling speed has failed.
pub const SPEED_MARGIN: f64 = 10.0;

/// Largest skew or tilt of a roller \[rad\]: 0.1 rad, against the roller's radial clearance over
/// its length (a few microradians to milliradians).
pub const MAX_TILT: f64 = 0.1;

/// The bounds of a run, set by the binding from the assembly's parameters (none: unbounded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// Largest deflection magnitude of each stage \[m\].
    pub deflection: [f64; MAX_STAGES],
    /// Range of the translating member's position \[m\].
    pub position: (f64, f64),
    /// The screw's first critical (whirling) speed \[rad/s\].
    pub critical_speed: f64,
    /// Largest radial float of a roller of each stage \[m\].
    pub float: [f64; MAX_STAGES],
    /// Largest skew or tilt of a roller \[rad\] ([`MAX_TILT`]).
    pub tilt: f64,
}

impl Default for Scale {
    /// No bounds.
    fn default() -> Scale {
        Scale {
            deflection: [f64::INFINITY; MAX_STAGES],
            position: (f64::NEG_INFINITY, f64::INFINITY),
            critical_speed: f64::INFINITY,
            float: [f64::INFINITY; MAX_STAGES],
            tilt: f64::INFINITY,
        }
    }
}

/// Err unless |value| <= bound (NaN is beyond any bound).
fn within(quantity: &'static str, value: f64, bound: f64) -> Result<(), Unphysical> {
    if value.abs() <= bound {
        Ok(())
    } else {
        Err(Unphysical {
            quantity,
            value,
            bound,
        })
    }
}

impl Scale {
    /// The largest drive speed magnitude of physical scale with the held inputs \[rad/s\].
    pub fn speed(&self, held: &Held) -> f64 {
        SPEED_MARGIN * self.critical_speed.max(held.speed_command.abs())
    }

    /// Err with the first quantity of the drive train's common state (drive, axial members)
    /// beyond its bound: `stages` stages of leads `lead` \[m\].
    pub fn check_prefix(
        &self,
        held: &Held,
        stages: usize,
        lead: &[f64; MAX_STAGES],
        y: &[f64],
    ) -> Result<(), Unphysical> {
        if held.torque_driven {
            within("the drive speed [rad/s]", y[OMEGA], self.speed(held))?;
        }
        let mut x_prev = 0.0;
        for i in 0..stages {
            let u = x_prev + lead[i] / (2.0 * PI) * y[PHI] - y[x(i)];
            within(
                "the deflection of a stage's threads and member [m]",
                u,
                self.deflection[i],
            )?;
            x_prev = y[x(i)];
        }
        let p = y[x(stages - 1)];
        let (lo, hi) = self.position;
        if !(p >= lo && p <= hi) {
            return Err(Unphysical {
                quantity: "the translating member's position [m]",
                value: p,
                bound: if p < lo { lo } else { hi },
            });
        }
        Ok(())
    }

    /// Err with the first roller-level quantity beyond its bound: each stage's cage speed and
    /// each simulated roller's orbit and spin rates, float, skew and tilt.
    pub(crate) fn check_rollers(
        &self,
        held: &Held,
        stages: &[Stage],
        layout: &Layout,
        y: &[f64],
    ) -> Result<(), Unphysical> {
        let speed = self.speed(held);
        for (i, st) in stages.iter().enumerate() {
            // The spin rate relative to the screw is r_s / r_r times the drive's at the rigid
            // kinematics; one more for the orbit (kinematics.rs).
            let ratio = 1.0 + st.screw_radius / st.roller_radius;
            let rate = ratio * speed;
            within(
                "a cage's speed [rad/s]",
                y[layout.stage[i] + body::SPEED],
                rate,
            )?;
            for j in 0..st.simulated {
                let o = layout.roller_offset(i, j);
                within(
                    "a roller's orbit rate [rad/s]",
                    y[o + roller::ORBIT_RATE],
                    rate,
                )?;
                within(
                    "a roller's spin rate [rad/s]",
                    y[o + roller::SPIN_RATE],
                    rate,
                )?;
                within(
                    "a roller's radial float [m]",
                    y[o + roller::FLOAT],
                    self.float[i],
                )?;
                within("a roller's skew [rad]", y[o + roller::SKEW], self.tilt)?;
                within("a roller's tilt [rad]", y[o + roller::TILT], self.tilt)?;
            }
        }
        Ok(())
    }
}

/// A plant's equations with the physical scale checked on every step's state: the drive
/// train's common state always, the rollers' slots when `rollers` is given (not with the
/// quasi-static level, whose roller slots hold the reference motion).
pub(crate) struct Bounded<'a, P> {
    /// The plant's equations.
    pub plant: &'a P,
    /// The bounds.
    pub scale: &'a Scale,
    /// The held inputs (the commanded speed).
    pub held: Held,
    /// Stages and leads of the drive train.
    pub stages: usize,
    /// Lead of each stage \[m\].
    pub lead: [f64; MAX_STAGES],
    /// The roller stages and the state layout, at roller level.
    pub rollers: Option<(&'a [Stage], &'a Layout)>,
}

impl<P: OdeSystem> OdeSystem for Bounded<'_, P> {
    fn dim(&self) -> usize {
        self.plant.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.plant.rhs(t, y, dy)
    }
    fn block(&self, k: usize) -> Option<(usize, usize)> {
        self.plant.block(k)
    }
    fn rhs_block(&self, k: usize, t: f64, y: &[f64], dy: &mut [f64]) -> bool {
        self.plant.rhs_block(k, t, y, dy)
    }
    fn physical(&self, t: f64, y: &[f64]) -> Result<(), Unphysical> {
        self.plant.physical(t, y)?;
        self.scale
            .check_prefix(&self.held, self.stages, &self.lead, y)?;
        if let Some((stages, layout)) = self.rollers {
            self.scale.check_rollers(&self.held, stages, layout, y)?;
        }
        Ok(())
    }
}

impl<P: Nominal> Nominal for Bounded<'_, P> {
    fn nominal(&self, i: usize) -> f64 {
        self.plant.nominal(i)
    }
}
