//! Smooth start of drive command and load (seeds 001/002: speed and load ramped from zero
//! over the first nut revolution). We use the C1 cubic STEP of ADAMS/RecurDyn
//! (STEP = h0 + (h1 - h0) z^2 (3 - 2 z)).

/// ADAMS STEP(x, x0, h0, x1, h1) = h0 + (h1 - h0) z^2 (3 - 2 z), z = (x - x0)/(x1 - x0)
/// clamped to [0, 1]; also the interpolation of the friction law ([`crate::roller_screw::contact`]).
pub fn step(x: f64, x0: f64, h0: f64, x1: f64, h1: f64) -> f64 {
    if x <= x0 {
        return h0;
    }
    if x >= x1 {
        return h1;
    }
    let z = (x - x0) / (x1 - x0);
    h0 + (h1 - h0) * z * z * (3.0 - 2.0 * z)
}

/// Ramp factor at `elapsed` seconds after the start, for a ramp of `duration` seconds.
/// A duration of zero (or less) means no ramp.
pub(crate) fn ramp_factor(elapsed: f64, duration: f64) -> f64 {
    if duration <= 0.0 {
        return 1.0;
    }
    step(elapsed, 0.0, 0.0, duration, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ramp_limits_and_mean() {
        assert_eq!(ramp_factor(-1.0, 0.1), 0.0);
        assert_eq!(ramp_factor(0.0, 0.1), 0.0);
        assert_eq!(ramp_factor(0.1, 0.1), 1.0);
        assert_eq!(ramp_factor(5.0, 0.0), 1.0);
        assert_relative_eq!(ramp_factor(0.05, 0.1), 0.5, max_relative = 1e-15);
        // Mean value 1/2: a ramp of duration T at speed w turns w T / 2 (one revolution for
        // T = 4 pi / w, 0.1 s at 1200 rpm). Simpson on the cubic is exact.
        let t = 0.1;
        let mean = (ramp_factor(0.0, t) + 4.0 * ramp_factor(t / 2.0, t) + ramp_factor(t, t)) / 6.0;
        assert_relative_eq!(mean, 0.5, max_relative = 1e-15);
    }
}
