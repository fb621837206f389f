//! The transmission error's spectrum in orders of the drive rotation: amplitudes at the
//! orders where the mechanism's sources sit, accumulated over the statistics window from
//! every accepted integrator step (so, like the other statistics, independent of the output
//! interval).
//!
//! For an order k the window's Fourier coefficient over the drive angle phi is
//!   S_k = integral (e - a - b p) exp(-i k phi) dphi,   A_k = 2 |S_k| / Phi,
//! with Phi the angle the window spans, p the angle from its start and a + b p the
//! least-squares line of e over the window: mean and trend are taken out exactly (their own
//! coefficients, summed with the same trapezoids), so neither the transmission error's large
//! static part nor a drift across the window (a cumulative lead error, say) leaks into the
//! orders when the window is not a whole number of periods. Trapezoidal in phi over the
//! accepted steps (fmu-pack/doc/physics.md, Transmission error spectrum).

use crate::roller_screw::design::StageDesign;
use crate::roller_screw::rollers::RollerLayout;
use serde::{Deserialize, Serialize};

/// How many orders are tracked: drive (1x), orbit, roller pass, roller spin, gear mesh, the
/// stage's thread engagement.
pub const ORDERS: usize = 6;

/// The orders of a stage, per drive revolution: the drive itself (1), the rollers' orbit
/// (omega_c / omega), the rollers passing a point of the driven member (n |1 - omega_c /
/// omega|), the rollers' spin relative to the cage (one thread ridge per roller revolution:
/// the thread-engagement order of a single-start roller), the gear mesh (z_mating |g -
/// omega_c / omega|, g = 1 when the gear member turns with the drive, 0 when it is fixed),
/// and the stage's thread-engagement order, [`engagement_multiple`] times the spin order
/// (where the sum of every roller's engagement fluctuation first survives).
pub fn orders(s: &StageDesign, layout: &RollerLayout) -> [f64; ORDERS] {
    let (orbit, spin_rel, g) = stage_kinematics(s, layout);
    [
        1.0,
        orbit,
        s.roller_count.max(1) as f64 * (1.0 - orbit).abs(),
        spin_rel.abs(),
        s.mating_gear_teeth as f64 * (g - orbit).abs(),
        engagement_multiple(s) * spin_rel.abs(),
    ]
}

/// The multiple of the spin order at which the stage's engagement fluctuation first appears
/// (engagement.rs): roller j's screw-side phase is n_s j / n pitches ahead, so the sum over
/// the rollers of a side's kappa keeps only its harmonics m with n | m n_s, the multiples of
/// n / gcd(n, n_s); the lower of the screw's and the nut's. With n_s = n_n and a mating
/// tooth count that is a multiple of gcd(n, n_s) it is the number of phase groups.
pub fn engagement_multiple(s: &StageDesign) -> f64 {
    use crate::roller_screw::engagement::gcd;
    let n = s.roller_count.max(1) as u64;
    let side = |starts: i32| n / gcd(n, starts.unsigned_abs() as u64);
    side(s.screw_starts).min(side(s.nut_starts)) as f64
}

/// (orbit, spin relative to the orbit, gear member's rotation) per drive rotation.
fn stage_kinematics(s: &StageDesign, layout: &RollerLayout) -> (f64, f64, f64) {
    let r = layout.ratios(s);
    (r.orbit, r.spin, r.gear_turns)
}

/// How the orders' angles follow the state: with rollers, from the first roller's orbit
/// angle alpha and absolute spin psi (the rollers creep behind the rigid kinematics, and a
/// mesh order taken as k phi would drift off the real mesh frequency); without, k phi.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Angles {
    /// Roller count n, mating teeth z, gear member's rotation per drive rotation g.
    pub rollers: f64,
    /// Mating gear teeth z \[-\].
    pub teeth: f64,
    /// 1 when the gear member turns with the drive, 0 when fixed \[-\].
    pub gear_turns: f64,
    /// Signs that make the spin and mesh angles grow with the drive angle \[-\].
    pub spin_sign: f64,
    /// Sign of the mesh angle \[-\].
    pub mesh_sign: f64,
    /// The engagement order's multiple of the spin order \[-\].
    pub engagement: f64,
}

impl Angles {
    /// The basis angles of the orders at drive angle phi, orbit angle alpha and absolute
    /// spin psi: phi, alpha, n (phi - alpha), +-(psi - alpha), +-z (g phi - alpha),
    /// +-G_e (psi - alpha).
    pub fn at(&self, phi: f64, alpha: f64, psi: f64) -> [f64; ORDERS] {
        [
            phi,
            alpha,
            self.rollers * (phi - alpha),
            self.spin_sign * (psi - alpha),
            self.mesh_sign * self.teeth * (self.gear_turns * phi - alpha),
            self.engagement * self.spin_sign * (psi - alpha),
        ]
    }
}

/// The angle basis of a stage's orders (see [`Angles`]).
pub fn angles(s: &StageDesign, layout: &RollerLayout) -> Angles {
    let (orbit, spin_rel, g) = stage_kinematics(s, layout);
    Angles {
        rollers: s.roller_count.max(1) as f64,
        teeth: s.mating_gear_teeth as f64,
        gear_turns: g,
        spin_sign: spin_rel.signum(),
        mesh_sign: (g - orbit).signum(),
        engagement: engagement_multiple(s),
    }
}

/// The running Fourier sums of one window. Saved (serde): the sums; the orders follow from
/// the design ([`Spectrum::restored`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    #[serde(skip)]
    orders: [f64; ORDERS],
    /// Integral of e exp(-i theta_k) dphi: real and imaginary parts.
    re: [f64; ORDERS],
    im: [f64; ORDERS],
    /// Integral of exp(-i theta_k) dphi and of p exp(-i theta_k) dphi (p = phi - phi_0, the
    /// angle from the window's start), for taking out the mean and the trend.
    unit_re: [f64; ORDERS],
    unit_im: [f64; ORDERS],
    ramp_re: [f64; ORDERS],
    ramp_im: [f64; ORDERS],
    /// Integrals of e, p e and p^2 over dphi; the angle spanned; the window's start angle;
    /// the last sample.
    integral: f64,
    integral_pe: f64,
    integral_p2: f64,
    span: f64,
    start: f64,
    last_angle: f64,
    last_angles: [f64; ORDERS],
    last_value: f64,
    started: bool,
}

impl Spectrum {
    /// An empty window for these orders.
    pub fn new(orders: [f64; ORDERS]) -> Spectrum {
        Spectrum {
            orders,
            ..Default::default()
        }
    }

    /// The orders tracked.
    pub fn orders(&self) -> [f64; ORDERS] {
        self.orders
    }

    /// Adds the sample e at drive angle phi, the orders' angles k phi (the trapezoid from
    /// the previous sample).
    pub fn add(&mut self, phi: f64, e: f64) {
        let angles = std::array::from_fn(|k| self.orders[k] * phi);
        self.add_at(phi, angles, e);
    }

    /// Adds the sample e at drive angle phi with the orders' angles given (from the state:
    /// [`Angles::at`]).
    pub fn add_at(&mut self, phi: f64, angles: [f64; ORDERS], e: f64) {
        if self.started {
            let d = phi - self.last_angle;
            let (p1, p0) = (phi - self.start, self.last_angle - self.start);
            for (k, (now, before)) in angles.iter().zip(self.last_angles).enumerate() {
                let (s1, c1) = now.sin_cos();
                let (s0, c0) = before.sin_cos();
                // exp(-i theta_k) = cos - i sin
                self.re[k] += 0.5 * d * (e * c1 + self.last_value * c0);
                self.im[k] -= 0.5 * d * (e * s1 + self.last_value * s0);
                self.unit_re[k] += 0.5 * d * (c1 + c0);
                self.unit_im[k] -= 0.5 * d * (s1 + s0);
                self.ramp_re[k] += 0.5 * d * (p1 * c1 + p0 * c0);
                self.ramp_im[k] -= 0.5 * d * (p1 * s1 + p0 * s0);
            }
            self.integral += 0.5 * d * (e + self.last_value);
            self.integral_pe += 0.5 * d * (p1 * e + p0 * self.last_value);
            self.integral_p2 += 0.5 * d * (p1 * p1 + p0 * p0);
            self.span += d;
        } else {
            self.start = phi;
        }
        self.started = true;
        self.last_angle = phi;
        self.last_angles = angles;
        self.last_value = e;
    }

    /// Amplitudes A_k = 2 |S_k| / Phi with the least-squares line a + b p over the window
    /// taken out (its coefficients a U_k + b V_k) \[same unit as e\]; zero until the window
    /// spans an angle.
    pub fn amplitudes(&self) -> [f64; ORDERS] {
        let phi = self.span;
        if phi.abs() <= 0.0 {
            return [0.0; ORDERS];
        }
        // Normal equations of the line over the window: [Phi, P1; P1, P2] [a; b] = [E0; E1],
        // with P1 = integral p dphi = Phi^2 / 2 exactly for the trapezoids of a straight p.
        let (p1, p2) = (0.5 * phi * phi, self.integral_p2);
        let det = phi * p2 - p1 * p1;
        let (a, b) = if det.abs() > 1e-12 * phi * p2 {
            (
                (p2 * self.integral - p1 * self.integral_pe) / det,
                (phi * self.integral_pe - p1 * self.integral) / det,
            )
        } else {
            (self.integral / phi, 0.0)
        };
        std::array::from_fn(|k| {
            let re = self.re[k] - a * self.unit_re[k] - b * self.ramp_re[k];
            let im = self.im[k] - a * self.unit_im[k] - b * self.ramp_im[k];
            2.0 * re.hypot(im) / phi.abs()
        })
    }

    /// The sums as numbers (the orders not), for checking a restored state.
    pub fn values(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(Self::VALUES);
        for a in [
            &self.re,
            &self.im,
            &self.unit_re,
            &self.unit_im,
            &self.ramp_re,
            &self.ramp_im,
            &self.last_angles,
        ] {
            v.extend_from_slice(a);
        }
        v.extend_from_slice(&[
            self.integral,
            self.integral_pe,
            self.integral_p2,
            self.span,
            self.start,
            self.last_angle,
            self.last_value,
            if self.started { 1.0 } else { 0.0 },
        ]);
        v
    }

    /// Number of values [`Spectrum::values`] gives.
    pub const VALUES: usize = 7 * ORDERS + 8;

    /// A deserialized window checked and given its orders (they follow from the design);
    /// Err if a sum is not finite.
    pub fn restored(self, orders: [f64; ORDERS]) -> Result<Spectrum, String> {
        if !self.values().iter().all(|x| x.is_finite()) {
            return Err("state holds a corrupt transmission-error spectrum".into());
        }
        Ok(Spectrum { orders, ..self })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn a_harmonic_on_a_large_mean_shows_at_its_order_only() {
        // e = m + c phi + A sin(k phi + p) + B cos(j phi) on uneven steps over 7.3 revolutions
        // (not a whole number of any period): A at order k, B at order j, nothing elsewhere,
        // the large mean and the drift (15 times B over the window) taken out.
        let orders = [1.0, 0.625, 3.375, 1.875, 28.125, 5.625];
        let (m, a, b) = (-31.96e-6, 0.05e-6, 0.02e-6);
        let mut s = Spectrum::new(orders);
        let n = 200_000;
        let span = 7.3 * 2.0 * PI;
        for i in 0..=n {
            // uneven steps, as an adaptive integrator takes them
            let u = i as f64 / n as f64;
            let phi = span * (u + 0.3 * u * (1.0 - u) * (40.0 * u).sin() / 40.0);
            // a drift across the window as a cumulative lead error gives it: 0.3 um
            let e =
                m + 0.3e-6 * phi / span + a * (28.125 * phi + 0.4).sin() + b * (1.875 * phi).cos();
            s.add(phi, e);
        }
        let amp = s.amplitudes();
        // Over R revolutions that are not whole periods, a harmonic of amplitude B at order j
        // leaks at most B / (pi |j - k| R) into order k (its own estimate is off by at most
        // B / (pi (j + k) R), the image at -j): the bounds below, a few per cent above them.
        let r = 7.3;
        let leak =
            |k: f64| 1.05 * (a / (PI * (28.125 - k).abs() * r) + b / (PI * (1.875 - k).abs() * r));
        let own4 = 1.05 * (a / (PI * 56.25 * r) + b / (PI * 26.25 * r));
        let own3 = 1.05 * (b / (PI * 3.75 * r) + a / (PI * 26.25 * r));
        assert!(
            (amp[4] - a).abs() <= own4,
            "{:e} vs {a:e} within {own4:e}",
            amp[4]
        );
        assert!(
            (amp[3] - b).abs() <= own3,
            "{:e} vs {b:e} within {own3:e}",
            amp[3]
        );
        assert_relative_eq!(amp[4], a, max_relative = 3e-3);
        for k in [0, 1, 2, 5] {
            assert!(
                amp[k] <= leak(orders[k]),
                "order {}: {:e} > {:e}",
                orders[k],
                amp[k],
                leak(orders[k])
            );
            assert!(amp[k] < 0.1 * b);
        }
        // Through the state codec and back: the same sums; a NaN sum is refused.
        let mut bytes = Vec::new();
        crate::ode::codec::put(&mut bytes, &s);
        let saved: Spectrum = crate::ode::codec::take(&mut &bytes[..]).unwrap();
        assert_eq!(saved.restored(orders).unwrap(), s);
        let bad = Spectrum {
            unit_re: [f64::NAN; ORDERS],
            ..s
        };
        assert!(bad.restored(orders).is_err());
    }
}
