//! The transmission error with its drift taken out: a least-squares straight line of the TE
//! over the travel, fitted over the window after the ramp from every accepted integrator
//! step, and what is left (physics.md, Transmission error spectrum, "Drift and dynamic TE").
//!
//! Why: with perfect geometry the TE's peak to peak over a window is the load-induced change
//! of lead, F / (E A) times the travel in the window (the long member's compliance between
//! its support and the moving engagement): a drift that grows with the window and says
//! nothing of the vibration. The line's slope is that lead change (and any cumulative lead
//! deviation), its residual the dynamic transmission error, comparable across speeds and
//! window lengths.
//!
//! The fit weighs the TE as the piecewise-linear function of the travel through the accepted
//! steps (integrals over |dx|, exact for that interpolant), so that it does not depend on where
//! the integrator put its steps. The residual's extremes over that interpolant lie at the
//! steps, and for any slope b the largest e - b x over the points lies on their upper convex
//! hull (the smallest on the lower one), so the hulls, kept as the points arrive, give the
//! peak to peak for the final slope without storing every step.

use serde::{Deserialize, Serialize};

/// The running fit and hulls (state: saved with the simulation).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detrend {
    /// Travel and TE of the first point, the origins of x and e (keep the sums well
    /// conditioned: the TE's static offset is thousands of times its residual) \[m\].
    origin: f64,
    origin_e: f64,
    /// Integrals over |dx| of 1, x, x^2, e, x e, e^2 \[m\], ... .
    sums: [f64; 6],
    /// The last point (x relative to the origin, e) \[m\].
    last: Option<(f64, f64)>,
    /// Upper and lower convex hulls of the points, sorted by x.
    upper: Vec<(f64, f64)>,
    lower: Vec<(f64, f64)>,
}

/// What the fit gives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DetrendSummary {
    /// Slope of the least-squares line, TE per travel \[-\].
    pub slope: f64,
    /// The line's change over the window's travel, slope times (largest - smallest travel)
    /// \[m\].
    pub drift: f64,
    /// Peak to peak of the TE minus the line \[m\].
    pub peak_to_peak: f64,
    /// RMS of the TE minus the line (weighted by travel) \[m\].
    pub rms: f64,
}

/// Whether b lies on or below the segment from a to c (for the upper hull; the lower hull
/// flips the signs of e).
fn below(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> bool {
    // Cross product of (b - a) and (c - a): >= 0 when b is on or below the line a-c
    // (x sorted a < b < c).
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0) >= 0.0
}

/// Inserts p into the upper hull `h` (sorted by x).
fn insert_upper(h: &mut Vec<(f64, f64)>, p: (f64, f64)) {
    let k = h.partition_point(|q| q.0 < p.0);
    if k < h.len() && h[k].0 == p.0 {
        if h[k].1 >= p.1 {
            return;
        }
        h.remove(k);
    }
    if k > 0 && k < h.len() && below(h[k - 1], p, h[k]) {
        return;
    }
    h.insert(k, p);
    // Points left of p that it hides.
    let mut k = k;
    while k >= 2 && below(h[k - 2], h[k - 1], h[k]) {
        h.remove(k - 1);
        k -= 1;
    }
    // And right of it.
    while k + 2 < h.len() && below(h[k], h[k + 1], h[k + 2]) {
        h.remove(k + 1);
    }
}

impl Detrend {
    /// Adds the point of travel `x` \[m\] and transmission error `e` \[m\].
    pub fn add(&mut self, x: f64, e: f64) {
        if self.last.is_none() && self.upper.is_empty() {
            self.origin = x;
            self.origin_e = e;
        }
        let (x, e) = (x - self.origin, e - self.origin_e);
        if let Some((x0, e0)) = self.last {
            let w = (x - x0).abs();
            let s = &mut self.sums;
            s[0] += w;
            s[1] += w * (x0 + x) / 2.0;
            s[2] += w * (x0 * x0 + x0 * x + x * x) / 3.0;
            s[3] += w * (e0 + e) / 2.0;
            s[4] += w * (2.0 * x0 * e0 + x0 * e + x * e0 + 2.0 * x * e) / 6.0;
            s[5] += w * (e0 * e0 + e0 * e + e * e) / 3.0;
        }
        self.last = Some((x, e));
        insert_upper(&mut self.upper, (x, e));
        insert_upper(&mut self.lower, (x, -e));
    }

    /// The fit and the residual's peak to peak and RMS (zeros before the travel has grown).
    pub fn summary(&self) -> DetrendSummary {
        let [s, sx, sxx, se, sxe, see] = self.sums;
        let det = s * sxx - sx * sx;
        if s <= 0.0 || det <= 0.0 {
            return DetrendSummary::default();
        }
        let b = (s * sxe - sx * se) / det;
        let a = (se - b * sx) / s;
        let mean_square =
            (see - 2.0 * a * se - 2.0 * b * sxe + a * a * s + 2.0 * a * b * sx + b * b * sxx) / s;
        let top = self
            .upper
            .iter()
            .map(|p| p.1 - b * p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        let bottom = self
            .lower
            .iter()
            .map(|p| -p.1 - b * p.0)
            .fold(f64::INFINITY, f64::min);
        let span = match (self.upper.first(), self.upper.last()) {
            (Some(l), Some(r)) => r.0 - l.0,
            _ => 0.0,
        };
        DetrendSummary {
            slope: b,
            drift: b * span,
            peak_to_peak: top - bottom,
            rms: mean_square.max(0.0).sqrt(),
        }
    }

    /// Whether every stored number is finite (a restored state is checked).
    pub fn is_finite(&self) -> bool {
        let pts = self.upper.iter().chain(&self.lower);
        self.origin.is_finite()
            && self.origin_e.is_finite()
            && self.sums.iter().all(|x| x.is_finite())
            && self
                .last
                .is_none_or(|(x, e)| x.is_finite() && e.is_finite())
            && pts.into_iter().all(|(x, e)| x.is_finite() && e.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_straight_line_leaves_nothing_and_gives_its_slope() {
        let mut d = Detrend::default();
        for k in 0..=1000 {
            let x = 0.1 + k as f64 * 1e-5;
            d.add(x, 3e-6 - 1.2e-4 * x);
        }
        let s = d.summary();
        assert_relative_eq!(s.slope, -1.2e-4, max_relative = 1e-9);
        assert_relative_eq!(s.drift, -1.2e-4 * 1e-2, max_relative = 1e-9);
        // Zero to rounding: the residual from the sums cancels to about 1e-8 of the TE's
        // change over the window (1.2 um here), the hulls' to 1e-16 of it.
        assert!(s.peak_to_peak.abs() < 1e-18 && s.rms < 1e-13, "{s:?}");
        // The hulls of collinear points keep their ends and a few points the rounding of x
        // puts off the line.
        assert!(d.upper.len() <= 8 && d.lower.len() <= 8, "{d:?}");
    }

    #[test]
    fn a_sine_on_a_drift_is_found_whatever_the_window_and_the_step_order() {
        // e = -c x + A sin(2 pi x / L) + an offset: what is left after the line is the sine,
        // peak to peak about 2 A and RMS about A / sqrt(2), less the tilt the line takes from the sine
        // over a finite window (its least-squares slope over P periods is -6 A / (pi P^2 L)),
        // whatever the window's length, while the raw peak to peak grows with it; for points
        // given in any order the hulls' extremes are the brute-force ones.
        let (c, amp, period) = (1.5e-4, 1e-8, 1e-3);
        let run = |periods: usize, shuffle: bool| {
            let n = 400 * periods;
            let m = n + 1;
            let idx: Vec<usize> = if shuffle {
                // A fixed permutation (7919 is prime, coprime with m here).
                (0..m).map(|k| (k * 7919) % m).collect()
            } else {
                (0..m).collect()
            };
            let mut d = Detrend::default();
            let mut pts = Vec::new();
            for &k in &idx {
                let x = 0.05 + k as f64 * period / 400.0;
                let e = -40e-6 - c * x + amp * (2.0 * std::f64::consts::PI * x / period).sin();
                pts.push((x, e));
                d.add(x, e);
            }
            (d.summary(), pts)
        };
        let brute = |s: &DetrendSummary, pts: &[(f64, f64)]| {
            let r: Vec<f64> = pts.iter().map(|p| p.1 - s.slope * p.0).collect();
            r.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - r.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        for periods in [1, 3, 10] {
            let (s, pts) = run(periods, false);
            let tilt = 6.0 * amp / (std::f64::consts::PI * (periods * periods) as f64 * period);
            assert_relative_eq!(s.slope, -c - tilt, max_relative = 1e-3);
            let p = periods as f64;
            // The residual is the sine less a line changing by tilt P L over the window.
            let lean = tilt * p * period;
            assert!(
                (s.peak_to_peak - 2.0 * amp).abs() <= lean * (1.0 + 1e-6),
                "{periods}: {s:?}"
            );
            // The line takes slope^2 Var(x) of the sine's mean square A^2 / 2.
            let pi2 = std::f64::consts::PI * std::f64::consts::PI;
            let rms = amp * (0.5 - 3.0 / (pi2 * p * p)).sqrt();
            assert_relative_eq!(s.rms, rms, max_relative = 1e-3);
            assert_relative_eq!(s.peak_to_peak, brute(&s, &pts), max_relative = 1e-9);
            // The raw peak to peak is the drift over the window, growing with it.
            assert!(c * p * period > 5.0 * s.peak_to_peak);
        }
        // Travel going back and forth: another interpolant, so another fit, but the hulls
        // still give the brute-force extremes for it.
        let (s, pts) = run(3, true);
        assert_relative_eq!(s.peak_to_peak, brute(&s, &pts), max_relative = 1e-9);
    }
}
