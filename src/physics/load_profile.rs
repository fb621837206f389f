//! A force as a piecewise-linear function of time: the plant of the `LoadProfile` FMU.
//!
//! Between two points (t_k, F_k) and (t_k+1, F_k+1) the force is the linear interpolation
//! F = F_k + (F_k+1 - F_k) (t - t_k) / (t_k+1 - t_k); before the first point it is F_1, after
//! the last one F_n (held). The times must increase strictly.

/// Largest number of points.
pub const MAX_POINTS: usize = 16;

/// The table (times strictly increasing, at least one point).
#[derive(Clone, Debug, PartialEq)]
pub struct ForceProfile {
    times: Vec<f64>,
    forces: Vec<f64>,
}

impl ForceProfile {
    /// The profile of the points, or why they are not one (count, finite values, order).
    pub fn new(times: &[f64], forces: &[f64]) -> Result<ForceProfile, String> {
        let n = times.len();
        if n == 0 || n > MAX_POINTS || forces.len() != n {
            return Err(format!(
                "a profile takes 1 to {MAX_POINTS} points with one time and one force each ({} times, {} forces given)",
                n,
                forces.len()
            ));
        }
        for k in 0..n {
            if !times[k].is_finite() || !forces[k].is_finite() {
                return Err(format!("point {} is not finite", k + 1));
            }
            if k > 0 && times[k] <= times[k - 1] {
                return Err(format!(
                    "the times must increase strictly: point {} at {} s is not after point {} at {} s",
                    k + 1,
                    times[k],
                    k,
                    times[k - 1]
                ));
            }
        }
        Ok(ForceProfile {
            times: times.to_vec(),
            forces: forces.to_vec(),
        })
    }

    /// The force at time `t` \[N\].
    pub fn force(&self, t: f64) -> f64 {
        let (ts, fs) = (&self.times, &self.forces);
        let n = ts.len();
        if t <= ts[0] {
            return fs[0];
        }
        if t >= ts[n - 1] {
            return fs[n - 1];
        }
        // The segment [t_k, t_k+1) holding t (n <= 16: a linear search).
        let k = ts.iter().rposition(|&x| x <= t).unwrap_or(0);
        let s = (t - ts[k]) / (ts[k + 1] - ts[k]);
        fs[k] + (fs[k + 1] - fs[k]) * s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_between_points_and_holds_outside() {
        let p = ForceProfile::new(&[0.0, 0.05, 0.1, 0.3], &[0.0, -20e3, -20e3, 5e3]).unwrap();
        // By hand: a quarter of the way from 0 to -20 kN at 12.5 ms; 3/4 of the way from
        // -20 kN to 5 kN at 0.25 s: -20e3 + 0.75 * 25e3 = -1250 N.
        assert!((p.force(0.0125) - -5e3).abs() < 1e-9);
        assert!((p.force(0.25) - -1250.0).abs() < 1e-9);
        assert_eq!(p.force(0.07), -20e3);
        assert_eq!(p.force(-1.0), 0.0);
        assert_eq!(p.force(0.3), 5e3);
        assert_eq!(p.force(7.0), 5e3);
        for (t, f) in [(0.0, 0.0), (0.05, -20e3), (0.1, -20e3)] {
            assert_eq!(p.force(t), f, "at the point {t} s");
        }
        let one = ForceProfile::new(&[1.0], &[42.0]).unwrap();
        assert_eq!(one.force(0.0), 42.0);
        assert_eq!(one.force(2.0), 42.0);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(ForceProfile::new(&[0.0, 0.0], &[1.0, 2.0])
            .unwrap_err()
            .contains("increase"));
        assert!(ForceProfile::new(&[0.0, f64::NAN], &[1.0, 2.0]).is_err());
        assert!(ForceProfile::new(&[], &[]).is_err());
        assert!(ForceProfile::new(&[0.0; 17], &[0.0; 17]).is_err());
    }
}
