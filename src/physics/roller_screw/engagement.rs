//! Discrete thread engagement and the rollers' phase groups (fmu-pack/doc/physics.md,
//! Discrete thread engagement).
//!
//! Along one side of a roller the contacts sit one pitch P apart; in the roller's frame they
//! sit where the member's helix crosses the roller's orbit angle, at
//!   xi_k = phase + k P,  phase = (z_m - z) + L_m (a - th_m) / 2 pi  (mod P),
//! z_m, th_m the member's axial position and angle, L_m its signed lead, z the roller's axial
//! position and a its (absolute) orbit angle: the approach formulas of rollers/contacts.rs
//! without the roller's own helix. At the rigid kinematics the approach is constant, so the
//! phase moves like the roller's helix, P_r (a - psi) / 2 pi: one pitch per roller revolution
//! relative to the cage on both sides (the thread-engagement order, spectrum.rs). The roller's
//! threaded length L in contact is a window fixed to the roller; over a chamfer (or relief)
//! of length c at each end a ridge's contact ramps in with a raised cosine,
//!   w(xi) = 1 for |xi| <= L/2 - c,  (1 + cos(pi (|xi| - L/2 + c) / c)) / 2 up to |xi| = L/2,
//! and the engaged ridge count is N_eff(phase) = sum_k w(xi_k). Its mean over a period is
//! int w / P = (L - c) / P (the ramp is point-symmetric about its midpoint). The window is a
//! box of width L - c convolved with the ramp's kernel of width c (the raised cosine's
//! derivative), so harmonic m of N_eff has the amplitude
//!   2 ((L - c) / P) |sinc(m (L - c) / P)| |cos(pi m c / P) / (1 - (2 m c / P)^2)|
//! (sinc x = sin(pi x) / (pi x)): N_eff is constant exactly when L - c is a whole number of
//! pitches (the kernel's factor cannot vanish at every harmonic: the chamfer only damps the
//! higher ones); otherwise a ridge entering at one end does not balance the one leaving at
//! the other and N_eff fluctuates like a gear's contact ratio.
//!
//! The side's stiffness scales with kappa = N_eff / N_mean (mean 1): the ridges of a side
//! carry the load in parallel at one approach, so the side's force is the sum of the ridges'
//! (exact for the Hertz contacts and the teeth, which sit per ridge; the body compliance that
//! the elastic model's load distribution includes is scaled along with them, an upper bound
//! of the fluctuation).

use crate::roller_screw::exact;
use std::f64::consts::PI;

/// `x.rem_euclid(p)` bit for bit for p > 0, without the library's remainder (a bit-by-bit long
/// division in software) in the common case: with q = trunc(x / p) below 2^26 the remainder
/// x - q p is formed exactly, Veltkamp's split p = p_hi + p_lo (26 and 27 bits; Dekker 1971)
/// making q p_hi and q p_lo exact and x - q p_hi exact by Sterbenz's lemma (the two are within
/// a factor two), so the one rounding of (x - q p_hi) - q p_lo returns the exact remainder,
/// which is representable; a quotient that the division rounded to the neighbouring integer
/// puts the result outside (-p, p) with x's sign, and then the library's remainder is taken.
/// The sign of a zero remainder is x's, and a negative one gets p added, as the library does.
#[inline(always)]
pub(crate) fn rem_euclid(x: f64, p: f64) -> f64 {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    const QUOTIENT: f64 = 67_108_864.0; // 2^26
    let t = x / p;
    if !(t.abs() < QUOTIENT && p > 0.0 && p < 1e300) {
        return x.rem_euclid(p);
    }
    let q = t as i64 as f64;
    let r = if q == 0.0 {
        x
    } else if q.abs() == 1.0 {
        x - q * p
    } else {
        let big = p * SPLIT;
        let p_hi = big - (big - p);
        let p_lo = p - p_hi;
        (x - q * p_hi) - q * p_lo
    };
    let fits = if x >= 0.0 {
        r >= 0.0 && r < p
    } else {
        r <= 0.0 && r > -p
    };
    if !fits {
        return x.rem_euclid(p);
    }
    let r = if r == 0.0 { 0.0f64.copysign(x) } else { r };
    if r < 0.0 {
        r + p
    } else {
        r
    }
}

/// sin and cos of theta = pi e / c on a ramp of length c, 0 < e < c, from e and c - e: the
/// angle reduced to |r| <= pi / 4 about 0, pi / 2 or pi (theta = r, pi / 2 + r, pi - r), where
/// the polynomial kernels hold ([`sin_cos_kernel`]); the library's sin_cos reduces any
/// argument and costs about three times as much.
#[inline(always)]
fn ramp_sin_cos(e: f64, rest: f64, c: f64) -> (f64, f64) {
    if e <= 0.25 * c {
        sin_cos_kernel(PI * e / c)
    } else if rest <= 0.25 * c {
        let (s, k) = sin_cos_kernel(PI * rest / c);
        (s, -k)
    } else {
        let (s, k) = sin_cos_kernel(PI * (e - 0.5 * c) / c);
        (k, -s)
    }
}

/// sin x and cos x for |x| <= pi / 4: fdlibm's kernels __kernel_sin and __kernel_cos (Sun
/// Microsystems 1993, k_sin.c and k_cos.c, the tail y = 0), minimax polynomials of degree 13
/// and 14 with a relative error below 2^-58 on the interval; the results are within an ulp.
#[inline(always)]
fn sin_cos_kernel(x: f64) -> (f64, f64) {
    const S1: f64 = -0.16666666666666632;
    const S2: f64 = 0.00833333333332249;
    const S3: f64 = -0.0001984126982985795;
    const S4: f64 = 2.7557313707070068e-06;
    const S5: f64 = -2.5050760253406863e-08;
    const S6: f64 = 1.58969099521155e-10;
    const C1: f64 = 0.0416666666666666;
    const C2: f64 = -0.001388888888887411;
    const C3: f64 = 2.480158728947673e-05;
    const C4: f64 = -2.7557314351390663e-07;
    const C5: f64 = 2.087572321298175e-09;
    const C6: f64 = -1.1359647557788195e-11;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let sin = x + z * x * (S1 + z * r);
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    // cos = 1 - z/2 + z r, the leading terms summed so that 1 - z/2 keeps its rounding error.
    let hz = 0.5 * z;
    let one = 1.0 - hz;
    let cos = one + (((1.0 - one) - hz) + z * r);
    (sin, cos)
}

/// The edges of an engagement window in whole pitches: flat part |xi| <= n_flat P + r_flat,
/// window |xi| < n_half P + r_half (0 <= r < P up to rounding) ([`Engagement::bounds`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RidgeBounds {
    n_flat: f64,
    r_flat: f64,
    n_half: f64,
    r_half: f64,
}

/// The engagement window of one roller side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Engagement {
    /// Whether the discrete engagement is modelled (false: kappa = 1).
    pub on: bool,
    /// Thread pitch P \[m\].
    pub pitch: f64,
    /// Threaded length of the roller in contact L \[m\].
    pub length: f64,
    /// Length c of the chamfer (relief) at each end over which a ridge's contact ramps in \[m\].
    pub chamfer: f64,
}

impl Engagement {
    /// No fluctuation: kappa = 1 at every phase.
    pub fn off(pitch: f64) -> Engagement {
        Engagement {
            on: false,
            pitch,
            length: pitch,
            chamfer: 0.0,
        }
    }

    /// The window w(xi) and dw/dxi at axial position xi from the roller centre \[-\], \[1/m\].
    #[inline(always)]
    pub fn window(&self, xi: f64) -> (f64, f64) {
        let a = xi.abs();
        let half = 0.5 * self.length;
        let flat = half - self.chamfer;
        if a <= flat {
            (1.0, 0.0)
        } else if a >= half {
            (0.0, 0.0)
        } else {
            let (s, c) = ramp_sin_cos(a - flat, half - a, self.chamfer);
            (0.5 * (1.0 + c), -0.5 * PI * s / self.chamfer * xi.signum())
        }
    }

    /// The engaged ridge count N_eff = sum_k w(phase + k P) and its derivative along the
    /// phase \[1/m\].
    #[inline(always)]
    pub fn ridges(&self, phase: f64) -> (f64, f64) {
        self.ridges_within(phase, &self.bounds())
    }

    /// The window's edges in whole pitches and remainders ([`RidgeBounds`]), what
    /// [`Engagement::ridges_within`] needs to place the ridges without a division.
    pub fn bounds(&self) -> RidgeBounds {
        let p = self.pitch;
        let half = 0.5 * self.length;
        let flat = half - self.chamfer;
        let n_flat = exact::floor(flat / p);
        let n_half = exact::floor(half / p);
        RidgeBounds {
            n_flat,
            r_flat: flat - n_flat * p,
            n_half,
            r_half: half - n_half * p,
        }
    }

    /// [`Engagement::ridges`] with the window's edges `b` from [`Engagement::bounds`] (formed
    /// once where many phases share the window).
    #[inline(always)]
    pub fn ridges_within(&self, phase: f64, b: &RidgeBounds) -> (f64, f64) {
        let p = self.pitch;
        if !phase.is_finite() {
            // A diverged state: no count (the integrator rejects the step).
            return (f64::NAN, f64::NAN);
        }
        // Exact remainder in [0, P) for any finite phase, so that the loops below run over
        // the few ridges on the ramps only.
        let phi = rem_euclid(phase, p);
        // The ridges on the flat part count one each; only those on the two ramps are
        // evaluated: k in [k0, k1) on the left ramp, (k2, k3] on the right. With the edges
        // e = n P + r (n whole, 0 <= r < P) and 0 <= phi < P, the bounds
        //   floor((e - phi) / P) = n - [phi > r],  ceil((-e - phi) / P) = -n - [phi + r >= P]
        // (the window is continuous with its slope at both edges, so a ridge that rounding
        // puts on the other side of an edge changes the sums only by rounding).
        let last_flat = if phi <= b.r_flat {
            b.n_flat
        } else {
            b.n_flat - 1.0
        };
        let first_flat = if phi + b.r_flat >= p {
            -b.n_flat - 1.0
        } else {
            -b.n_flat
        };
        let mut n = (last_flat - first_flat + 1.0).max(0.0);
        let mut dn = 0.0;
        let mut k = if phi + b.r_half >= p {
            -b.n_half - 1.0
        } else {
            -b.n_half
        };
        while k < first_flat {
            let (w, dw) = self.window(phi + k * p);
            n += w;
            dn += dw;
            k += 1.0;
        }
        let mut k = last_flat + 1.0;
        let end = if phi <= b.r_half {
            b.n_half
        } else {
            b.n_half - 1.0
        };
        while k <= end {
            let (w, dw) = self.window(phi + k * p);
            n += w;
            dn += dw;
            k += 1.0;
        }
        (n, dn)
    }

    /// Mean engaged ridge count N_mean = (L - c) / P \[-\].
    pub fn mean(&self) -> f64 {
        (self.length - self.chamfer) / self.pitch
    }

    /// kappa = N_eff / N_mean and d kappa / d phase \[1/m\] (1 and 0 when off).
    #[inline(always)]
    pub fn factor(&self, phase: f64) -> (f64, f64) {
        self.factor_within(phase, &self.bounds())
    }

    /// [`Engagement::factor`] with the window's edges from [`Engagement::bounds`].
    #[inline(always)]
    fn factor_within(&self, phase: f64, b: &RidgeBounds) -> (f64, f64) {
        if !self.on {
            return (1.0, 0.0);
        }
        let (n, dn) = self.ridges_within(phase, b);
        let m = self.mean();
        (n / m, dn / m)
    }

    /// The mean of kappa over the phase offsets `offsets` \[m\] and its derivative.
    #[inline(always)]
    pub fn mean_factor(&self, phase: f64, offsets: &[f64]) -> (f64, f64) {
        self.mean_factor_within(phase, offsets, &self.bounds())
    }

    /// [`Engagement::mean_factor`] with the window's edges from [`Engagement::bounds`].
    #[inline(always)]
    pub fn mean_factor_within(&self, phase: f64, offsets: &[f64], b: &RidgeBounds) -> (f64, f64) {
        if !self.on {
            return (1.0, 0.0);
        }
        if offsets.len() == 1 {
            return self.factor_within(phase + offsets[0], b);
        }
        let (mut k, mut dk) = (0.0, 0.0);
        for &o in offsets {
            let (a, b) = self.factor_within(phase + o, b);
            k += a;
            dk += b;
        }
        let n = offsets.len() as f64;
        (k / n, dk / n)
    }

    /// Peak to peak of kappa over one pitch of phase, sampled at 512 points \[-\].
    pub fn fluctuation(&self) -> f64 {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..512 {
            let k = self.factor(self.pitch * i as f64 / 512.0).0;
            lo = lo.min(k);
            hi = hi.max(k);
        }
        hi - lo
    }
}

/// Greatest common divisor.
pub fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The number of phase groups G of n rollers equally spaced on the orbit: roller j sees the
/// screw helix shifted by n_s j / n pitches, the nut's by n_n j / n and the mating gear by
/// z j / n teeth (mod 1); rollers j and j' share all three when n divides (j - j') n_s,
/// (j - j') n_n and (j - j') z, that is when n / gcd(n, n_s, n_n, z) divides j - j'. So the
/// groups are the residues of j modulo G = n / gcd(n, n_s, n_n, z), each of
/// g = gcd(n, n_s, n_n, z) rollers spaced 2 pi / g apart.
pub fn phase_groups(rollers: u64, screw_starts: u64, nut_starts: u64, mating_teeth: u64) -> u64 {
    let n = rollers.max(1);
    n / gcd(gcd(gcd(n, screw_starts), nut_starts), mating_teeth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_sin_cos_is_the_library_to_an_ulp() {
        for c in [0.3e-3, 0.45e-3, 1.0, 7.0] {
            for i in 1..20_000 {
                let e = c * i as f64 / 20_000.0;
                let (s, k) = ramp_sin_cos(e, c - e, c);
                let (s0, k0) = (PI * e / c).sin_cos();
                // Within a few ulp of one (the argument's own rounding is of that size).
                assert!(
                    (s - s0).abs() <= 4.0 * f64::EPSILON,
                    "sin at {e}/{c}: {s} vs {s0}"
                );
                assert!(
                    (k - k0).abs() <= 4.0 * f64::EPSILON,
                    "cos at {e}/{c}: {k} vs {k0}"
                );
            }
        }
        let mut worst = 0.0f64;
        for i in -10_000..=10_000 {
            let x = std::f64::consts::FRAC_PI_4 * i as f64 / 10_000.0;
            let (s, k) = sin_cos_kernel(x);
            let (s0, k0) = x.sin_cos();
            worst = worst.max((s - s0).abs() / s0.abs().max(f64::MIN_POSITIVE) / f64::EPSILON);
            worst = worst.max((k - k0).abs() / k0 / f64::EPSILON);
        }
        assert!(worst <= 1.0, "{worst} ulp");
    }

    #[test]
    fn rem_euclid_is_the_library_bit_for_bit() {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        // A simple generator (xorshift) for values over many magnitudes.
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for p in [1.5e-3, 1e-3, 1.75e-3, 4.5e-3, 0.7, 1.0, 3.0e-7, 12.345] {
            let mut xs = vec![
                0.0,
                -0.0,
                p,
                -p,
                2.0 * p,
                -2.0 * p,
                5e-324,
                -5e-324,
                1e-300,
                -1e-300,
                1e300,
                -1e300,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
            ];
            // Multiples of p and their neighbours (where the quotient rounds), up to and past
            // the fast path's 2^26.
            for k in [
                1.0, 2.0, 3.0, 7.0, 10.0, 1e3, 12345.0, 1e6, 6.7e7, 6.8e7, 1e9,
            ] {
                for sg in [1.0, -1.0] {
                    let m = sg * k * p;
                    let (mut lo, mut hi) = (m, m);
                    for _ in 0..4 {
                        lo = lo.next_down();
                        hi = hi.next_up();
                        xs.extend([lo, hi]);
                    }
                    xs.push(m);
                }
            }
            for _ in 0..20_000 {
                let mag = 10f64.powf(-12.0 + 20.0 * next());
                let sg = if next() < 0.5 { -1.0 } else { 1.0 };
                xs.push(sg * mag * p);
            }
            for x in xs {
                assert!(
                    same(rem_euclid(x, p), x.rem_euclid(p)),
                    "rem_euclid({x:e}, {p:e}) = {:e}, library {:e}",
                    rem_euclid(x, p),
                    x.rem_euclid(p)
                );
            }
        }
    }

    fn window(l: f64, c: f64) -> Engagement {
        Engagement {
            on: true,
            pitch: 1.5e-3,
            length: l,
            chamfer: c,
        }
    }

    #[test]
    fn ridge_count_is_a_brute_force_sum_over_the_window() {
        // Independent: every ridge position k P + phase for k in -100..100, the window written
        // out with its ramps as a linear interpolation of a fine table of the raised cosine.
        let p = 1.5e-3;
        for (l, c) in [(19.5e-3, 0.75e-3), (18.3e-3, 0.4e-3), (7.0e-3, 1.2e-3)] {
            let e = window(l, c);
            let mut n_sum = 0.0;
            let samples = 300;
            for i in 0..samples {
                let phase = p * i as f64 / samples as f64;
                let mut n = 0.0;
                for k in -100..100 {
                    let xi: f64 = phase + k as f64 * p;
                    let d = xi.abs() - (0.5 * l - c);
                    n += if d <= 0.0 {
                        1.0
                    } else if d >= c {
                        0.0
                    } else {
                        (0.5 * PI * d / c).cos().powi(2)
                    };
                }
                let (m, dm) = e.ridges(phase);
                assert!((m - n).abs() < 1e-12, "{l} {c} {phase}: {m} {n}");
                // The derivative against a central difference.
                let h = 1e-9;
                let fd = (e.ridges(phase + h).0 - e.ridges(phase - h).0) / (2.0 * h);
                assert!((dm - fd).abs() < 1e-3 / p, "{dm} {fd}");
                n_sum += n;
            }
            // The mean is (L - c) / P.
            let mean = n_sum / samples as f64;
            assert!((mean - e.mean()).abs() < 1e-9, "{mean} {}", e.mean());
        }
    }

    #[test]
    fn a_huge_or_non_finite_phase_returns() {
        let e = window(19.5e-3, 0.75e-3);
        let (n, _) = e.ridges(1e300);
        assert!((12.0..=14.0).contains(&n), "{n}");
        assert!(e.ridges(f64::INFINITY).0.is_nan());
        assert!(e.ridges(f64::NAN).0.is_nan());
    }

    #[test]
    fn the_count_is_constant_when_l_minus_c_is_whole_pitches() {
        let p = 1.5e-3;
        let e = window(12.0 * p + 0.6e-3, 0.6e-3);
        assert!(e.fluctuation() < 1e-12, "{}", e.fluctuation());
        let e = window(12.5 * p + 0.6e-3, 0.6e-3);
        assert!(e.fluctuation() > 0.02, "{}", e.fluctuation());
    }

    #[test]
    fn first_harmonic_is_the_box_times_the_ramp_kernel() {
        // The closed-form amplitude of the first harmonic of N_eff against a discrete Fourier
        // transform of the brute-force count.
        let p = 1.5e-3;
        for (l, c) in [(19.5e-3, 0.7e-3), (18.3e-3, 0.4e-3), (30.1e-3, 2.0e-3)] {
            let e = window(l, c);
            let samples = 1024;
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..samples {
                let x = i as f64 / samples as f64;
                let n = e.ridges(x * p).0;
                re += n * (2.0 * PI * x).cos();
                im += n * (2.0 * PI * x).sin();
            }
            let dft = 2.0 * re.hypot(im) / samples as f64;
            let w = (l - c) / p;
            let sinc = (PI * w).sin() / (PI * w);
            let kernel = (PI * c / p).cos() / (1.0 - (2.0 * c / p).powi(2));
            let closed = 2.0 * w * sinc.abs() * kernel.abs();
            assert!(
                (dft - closed).abs() < 1e-6 * closed.max(1e-3),
                "{dft} {closed}"
            );
        }
    }

    #[test]
    fn group_count_is_a_brute_force_enumeration_of_distinct_phases() {
        for n in 1..=14u64 {
            for ns in 1..=6u64 {
                for nn in [ns, ns + 1, 2 * ns] {
                    for z in [n, 2 * n + 1, 45, 90, 165] {
                        // Distinct (n_s j mod n, n_n j mod n, z j mod n) over j: the phases
                        // times n, so that the comparison is exact.
                        let mut seen = std::collections::BTreeSet::new();
                        for j in 0..n {
                            seen.insert((ns * j % n, nn * j % n, z * j % n));
                        }
                        assert_eq!(
                            phase_groups(n, ns, nn, z),
                            seen.len() as u64,
                            "n {n} n_s {ns} n_n {nn} z {z}"
                        );
                    }
                }
            }
        }
        // The defaults: nine rollers on three starts, 45 screw gear teeth: three groups; ten on
        // five starts with 90 ring gear teeth: two; eleven on five: eleven.
        assert_eq!(phase_groups(9, 3, 3, 45), 3);
        assert_eq!(phase_groups(10, 5, 5, 90), 2);
        assert_eq!(phase_groups(11, 5, 5, 165), 11);
    }
}
