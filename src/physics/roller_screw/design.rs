//! The design of a roller screw as plain value types: what the physics layer is built from.
//! Every field is SI; the bindings fill these from an FMU's parameters, and nothing here knows
//! of value references or variable names. Derived quantities (nut pitch diameter, lead, roller
//! mass) are computed from these, not stored.

/// One roller screw stage: thread and gear geometry, compliance, clearances and masses.
#[derive(Clone, Debug, PartialEq)]
pub struct StageDesign {
    /// Screw thread pitch diameter d_s \[m\].
    pub screw_pitch_diameter: f64,
    /// Roller thread pitch diameter d_r \[m\].
    pub roller_pitch_diameter: f64,
    /// Thread pitch P, common to screw, rollers and nut \[m\].
    pub pitch: f64,
    /// Screw thread starts n_s.
    pub screw_starts: i32,
    /// Roller thread starts n_r (1 in every PRSM design).
    pub roller_starts: i32,
    /// Nut thread starts n_n.
    pub nut_starts: i32,
    /// Thread flank angle beta from the radial plane \[rad\].
    pub flank_angle: f64,
    /// Number of rollers.
    pub roller_count: i32,
    /// Module of the synchronizing gears \[m\].
    pub gear_module: f64,
    /// Teeth of each roller gear.
    pub roller_gear_teeth: i32,
    /// Teeth of the gear the roller gears mesh with (ring gear or screw gear).
    pub mating_gear_teeth: i32,
    /// Axial damping of the stage's thread contacts \[N s/m\].
    pub axial_damping: f64,
    /// Engaged threads per roller and side.
    pub engaged_threads: i32,
    /// Tooth height from root to pitch line over the pitch, h_f / P.
    pub dedendum_ratio: f64,
    /// Crest height over the pitch line over the pitch, h_a / P, the smallest of screw,
    /// rollers and nut (only the truncated-contact check of the ratings uses it).
    pub addendum_ratio: f64,
    /// Outer diameter of the nut body \[m\].
    pub nut_outer_diameter: f64,
    /// Bore of a hollow screw (0: solid) \[m\].
    pub screw_bore: f64,
    /// Length of the screw as a column (buckling) \[m\].
    pub screw_length: f64,
    /// Screw load and nut support at the same end of the engagement.
    pub same_side_loading: bool,
    /// Extra axial clearance of the first nut-side thread, tapering to zero \[m\].
    pub thread_relief: f64,
    /// Threads over which `thread_relief` tapers to zero.
    pub thread_relief_threads: i32,
    /// Lead error of the nut thread per thread \[m\].
    pub pitch_error: f64,
    /// Extra axial clearance of each nut-side thread from the supported end \[m\]; its length
    /// is the most threads the model takes.
    pub nut_thread_modification: Vec<f64>,
    /// Extra axial clearance of each screw-side thread from the supported end \[m\].
    pub screw_thread_modification: Vec<f64>,
    /// Axial play of each roller thread contact between its flanks (roller level) \[m\].
    pub thread_clearance: f64,
    /// Face width of each synchronizing gear \[m\].
    pub gear_face_width: f64,
    /// Pressure angle of the synchronizing gears \[rad\].
    pub gear_pressure_angle: f64,
    /// Total backlash of each roller gear mesh on the line of action \[m\].
    pub gear_backlash: f64,
    /// Single tooth-pair mesh stiffness per face width c' \[N/m^2\].
    pub gear_tooth_stiffness: f64,
    /// Damping of each gear mesh on the line of action \[N s/m\].
    pub gear_damping: f64,
    /// Seed 000's meshing-impact velocity v_m (0: off) \[m/s\], used with perfect gears
    /// (`gear_accuracy_grade` 0).
    pub gear_impact_velocity: f64,
    /// ISO 1328-1:1995 flank tolerance grade of the roller and mating gears (0: perfect
    /// gears; 1 to 12: the grade's single pitch and profile deviations excite the mesh and
    /// set the meshing-impact velocity, gear.rs).
    pub gear_accuracy_grade: i32,
    /// Duration t_m of the meshing-impact pulse \[s\].
    pub gear_impact_duration: f64,
    /// Diameter of the roller journals \[m\].
    pub journal_diameter: f64,
    /// Radial clearance of a journal in its cage hole \[m\].
    pub journal_clearance: f64,
    /// Axial clearance of the cage between the washers, each side \[m\].
    pub washer_clearance: f64,
    /// Mass of the cage \[kg\].
    pub cage_mass: f64,
    /// Rotational inertia of the cage about the screw axis \[kg m^2\].
    pub cage_inertia: f64,
    /// Largest stage load of the precomputed force-deflection curve \[N\].
    pub max_load: f64,
    /// Lead errors of the screw's thread (perfect: [`LeadError::default`]).
    pub screw_lead_error: LeadError,
    /// Lead errors of the nut's thread.
    pub nut_lead_error: LeadError,
    /// Radial run-out of the screw's thread (perfect: [`RadialRunout::default`]).
    pub screw_runout: RadialRunout,
    /// Radial run-out of the nut's thread.
    pub nut_runout: RadialRunout,
    /// Errors of each roller, from roller 1 (missing rollers: perfect).
    pub roller_errors: Vec<RollerError>,
    /// Whether the discrete thread engagement is modelled (engagement.rs).
    pub discrete_engagement: bool,
    /// Threaded length of the roller in contact (0: engaged_threads pitches, see
    /// [`StageDesign::engagement`]) \[m\].
    pub roller_thread_length: f64,
    /// Chamfer (relief) at each end of the roller thread over which a ridge's contact ramps
    /// in \[m\].
    pub thread_chamfer: f64,
    /// Most phase groups the representative-roller model simulates; above it, one roller with
    /// the mean engagement of all \[-\].
    pub max_phase_groups: i32,
}

/// Radial run-out of a member's thread (fmu-pack/doc/physics.md, Manufacturing errors): the
/// pitch cylinder's axis lies off the member's rotation axis by the eccentricity e (half the
/// total indicated run-out, TIR = 2 e), towards material angle `phase`, so the thread surface
/// at material angle chi lies radially off its nominal place by
///   delta_r = e cos(chi - phase)   (outward from the member's axis).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RadialRunout {
    /// Eccentricity e (TIR / 2) \[m\].
    pub eccentricity: f64,
    /// Material angle of the offset \[rad\].
    pub phase: f64,
}

impl RadialRunout {
    /// The radial offset delta_r \[m\] of the thread surface at material angle chi and its
    /// derivative along chi \[m/rad\].
    #[inline(always)]
    pub fn at(&self, chi: f64) -> (f64, f64) {
        let (s, c) = (chi - self.phase).sin_cos();
        (self.eccentricity * c, -self.eccentricity * s)
    }

    /// The mean offset the rollers at home angles `homes` see, as the run-out a roller at
    /// home angle `home` would see: sum_j e cos(h_j + a - chi0 - phase) / N = e |S|
    /// cos(home + a - chi0 - phase + arg S), S = mean exp(i (h_j - home)). Over n >= 2
    /// equally spaced rollers S = 0: the once-per-revolution run-out averages out.
    pub fn mean_over(&self, homes: &[f64], home: f64) -> RadialRunout {
        if homes.is_empty() {
            return *self;
        }
        let n = homes.len() as f64;
        let (mut re, mut im) = (0.0, 0.0);
        for h in homes {
            let (s, c) = (h - home).sin_cos();
            re += c / n;
            im += s / n;
        }
        let m = re.hypot(im);
        // Below round-off the sum is zero: no direction to keep.
        if m < 1e-12 {
            return RadialRunout::default();
        }
        RadialRunout {
            eccentricity: self.eccentricity * m,
            phase: self.phase - im.atan2(re),
        }
    }

    /// Whether the member runs true.
    pub fn is_zero(&self) -> bool {
        self.eccentricity == 0.0
    }
}

/// Manufacturing errors of one roller (fmu-pack/doc/physics.md, Manufacturing errors).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RollerError {
    /// Deviation of the roller's pitch diameter from the nominal d_r (positive: larger) \[m\];
    /// its flanks stand Delta d / 2 further out radially into both the screw and the nut.
    pub pitch_diameter_deviation: f64,
    /// Cumulative pitch deviation of the roller thread: axial error per axial length \[-\];
    /// the flank at station xi from the roller centre lies axially off by this times xi.
    pub pitch_deviation: f64,
}

impl RollerError {
    /// The mean error of the rollers `indices` of `errors` (a missing roller is perfect): what
    /// one representative roller standing for them carries.
    pub fn mean_over(errors: &[RollerError], indices: &[usize]) -> RollerError {
        if indices.is_empty() {
            return RollerError::default();
        }
        let n = indices.len() as f64;
        let mut m = RollerError::default();
        for &j in indices {
            let e = errors.get(j).copied().unwrap_or_default();
            m.pitch_diameter_deviation += e.pitch_diameter_deviation / n;
            m.pitch_deviation += e.pitch_deviation / n;
        }
        m
    }

    /// Whether the roller is perfect.
    pub fn is_zero(&self) -> bool {
        self.pitch_diameter_deviation == 0.0 && self.pitch_deviation == 0.0
    }
}

/// Manufacturing lead error of a member's thread (fmu-pack/doc/physics.md, Lead errors): the
/// flank at material axial position zeta and material angle chi lies axially off its
/// nominal place by
///   e = deviation zeta + amplitude sin(order chi + phase),
/// a cumulative lead deviation (the thread stretched by `deviation` per unit length) and a
/// periodic deviation within one revolution (ISO 3408-3's travel variation v_2pi is its peak
/// to peak).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LeadError {
    /// Cumulative lead deviation: axial error per axial length \[-\].
    pub deviation: f64,
    /// Amplitude of the periodic deviation \[m\].
    pub amplitude: f64,
    /// Harmonic order of the periodic deviation per member revolution \[-\].
    pub order: i32,
    /// Phase of the periodic deviation \[rad\].
    pub phase: f64,
}

/// ISO 3408-3 tolerance classes as ball screw catalogues reproduce them: the permissible
/// travel variation within 300 mm of travel, v_300p, and within one revolution, v_2pi p
/// (defined for the positioning classes P1, P3 and P5 only) \[m\]. Our copy of the standard was
/// not at hand; the catalogue values are cited in fmu-pack/doc/references.md.
pub fn iso3408_class(class: i32) -> Option<(f64, f64)> {
    Some(match class {
        1 => (6e-6, 4e-6),
        3 => (12e-6, 6e-6),
        5 => (23e-6, 8e-6),
        7 => (52e-6, 0.0),
        9 => (130e-6, 0.0),
        10 => (210e-6, 0.0),
        _ => return None,
    })
}

impl LeadError {
    /// The worst case a tolerance class allows (see [`iso3408_class`]): the cumulative
    /// deviation v_300p over 300 mm, and a once-per-revolution deviation of peak to peak
    /// v_2pi p (amplitude v_2pi p / 2) at phase `phase`. The cumulative deviation is taken
    /// negative (a lead short of nominal): under a resisting load that is the sign that adds
    /// to the members' compliance drift (-F / (E A) of the travel) rather than cancelling it,
    /// the worse of the two signs for the transmission error in every design (issue 23:
    /// inverted default 1.398 against 0.678 um peak to peak, standard 5.49 against 3.49 um,
    /// lumped model; tested). Under an assisting load the other sign is the worse one: set the
    /// deviations explicitly.
    pub fn of_class(class: i32, phase: f64) -> Option<LeadError> {
        iso3408_class(class).map(|(v300, v2pi)| LeadError {
            deviation: -v300 / 0.3,
            amplitude: 0.5 * v2pi,
            order: 1,
            phase,
        })
    }

    /// The axial error e \[m\] and its partial derivatives along the material angle chi \[m/rad\]
    /// and the material axial position zeta \[-\].
    #[inline(always)]
    pub fn at(&self, chi: f64, zeta: f64) -> (f64, f64, f64) {
        let k = self.order as f64;
        let (s, c) = (k * chi + self.phase).sin_cos();
        (
            self.deviation * zeta + self.amplitude * s,
            self.amplitude * k * c,
            self.deviation,
        )
    }

    /// The same error seen by the mean over n rollers equally spaced in angle: the periodic
    /// part averages out unless its order is a multiple of n.
    pub fn mean_over(&self, rollers: usize) -> LeadError {
        let n = rollers.max(1) as i32;
        LeadError {
            amplitude: if self.order % n == 0 {
                self.amplitude
            } else {
                0.0
            },
            ..*self
        }
    }

    /// The same error seen by the mean over the rollers `members` of n rollers equally spaced
    /// in angle, evaluated at the angle of roller `rep` (the representative): roller k sits
    /// 2 pi (k - rep) / n further, so its periodic part is a sin(m chi + m delta_k + phase);
    /// the mean is a |S| sin(m chi + phase + arg S), S = mean of exp(i m delta_k). For a
    /// phase group (every G-th roller, g = n / G of them 2 pi / g apart) it is
    /// [`LeadError::mean_over`] of g; for all rollers, of n.
    pub fn mean_over_group(&self, rollers: usize, members: &[usize], rep: usize) -> LeadError {
        let n = rollers.max(1) as i64;
        let m = self.order as i64;
        let (mut re, mut im, mut whole) = (0.0, 0.0, 0usize);
        for &k in members {
            let r = (m * (k as i64 - rep as i64)).rem_euclid(n);
            if r == 0 {
                whole += 1;
                re += 1.0;
            } else {
                let (s, c) = (2.0 * std::f64::consts::PI * r as f64 / n as f64).sin_cos();
                re += c;
                im += s;
            }
        }
        if whole == members.len() {
            return *self;
        }
        let count = members.len().max(1) as f64;
        let (re, im) = (re / count, im / count);
        let size = re.hypot(im);
        if size < 1e-12 {
            return LeadError {
                amplitude: 0.0,
                ..*self
            };
        }
        LeadError {
            amplitude: self.amplitude * size,
            phase: self.phase + im.atan2(re),
            ..*self
        }
    }

    /// Whether the thread is perfect.
    pub fn is_zero(&self) -> bool {
        self.deviation == 0.0 && self.amplitude == 0.0
    }
}

impl StageDesign {
    /// Nut pitch diameter d_n = d_s + 2 d_r (assembly condition) \[m\].
    pub fn nut_pitch_diameter(&self) -> f64 {
        crate::roller_screw::kinematics::nut_pitch_diameter(
            self.screw_pitch_diameter,
            self.roller_pitch_diameter,
        )
    }

    /// The engagement window of a roller side (engagement.rs): the threaded length as set, or
    /// engaged_threads P (the roller thread length engaged_threads stands for), whose mean
    /// ridge count (L - c) / P = engaged_threads - c / P is not whole unless the chamfer is
    /// whole pitches.
    pub fn engagement(&self) -> crate::roller_screw::engagement::Engagement {
        if !self.discrete_engagement {
            return crate::roller_screw::engagement::Engagement::off(self.pitch);
        }
        let length = if self.roller_thread_length > 0.0 {
            self.roller_thread_length
        } else {
            self.engaged_threads.max(1) as f64 * self.pitch
        };
        crate::roller_screw::engagement::Engagement {
            on: true,
            pitch: self.pitch,
            length,
            chamfer: self.thread_chamfer,
        }
    }

    /// The number of phase groups of the stage's rollers ([`crate::roller_screw::engagement::phase_groups`]).
    pub fn phase_groups(&self) -> usize {
        crate::roller_screw::engagement::phase_groups(
            self.roller_count.max(1) as u64,
            self.screw_starts.unsigned_abs() as u64,
            self.nut_starts.unsigned_abs() as u64,
            self.mating_gear_teeth.unsigned_abs() as u64,
        ) as usize
    }

    /// Rollers the representative-roller model simulates: one per phase group, or one for the
    /// whole stage when there are more groups than `max_phase_groups`.
    pub fn representatives(&self) -> usize {
        let g = self.phase_groups();
        if g as i64 <= self.max_phase_groups.max(1) as i64 {
            g
        } else {
            1
        }
    }
}

/// Material of screw, rollers and nut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Density \[kg/m^3\].
    pub density: f64,
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio nu.
    pub poisson_ratio: f64,
    /// Yield strength, the short-column critical stress of seed 003 \[Pa\].
    pub yield_strength: f64,
    /// Intermediate-column constant a of sigma_c = a - b lambda \[Pa\].
    pub buckling_a: f64,
    /// Intermediate-column constant b of sigma_c = a - b lambda \[Pa\].
    pub buckling_b: f64,
    /// Slenderness above which Euler's formula applies.
    pub proportional_slenderness: f64,
    /// Allowable Hertz peak pressure of the thread contacts, the static capacity's criterion
    /// (ISO 76: 4200 MPa for point contact of bearing steel) \[Pa\].
    pub allowable_pressure: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn run_out_mean_is_the_direct_mean_over_any_set_of_rollers() {
        // The direct mean of e cos(h_j + x - phase) over the set, against the equivalent
        // run-out seen from the representative's home angle.
        let r = RadialRunout {
            eccentricity: 5e-6,
            phase: 0.4,
        };
        let n = 9;
        let home = |j: usize| 2.0 * PI * j as f64 / n as f64;
        for set in [
            vec![0usize],
            vec![0, 1],
            vec![2, 5, 7],
            vec![0, 3, 6],
            (0..n).collect(),
        ] {
            let homes: Vec<f64> = set.iter().map(|&j| home(j)).collect();
            let rep = homes[0];
            let m = r.mean_over(&homes, rep);
            for x in [0.0, 1.0, 2.5, -0.7] {
                let direct = homes.iter().map(|h| r.at(h + x).0).sum::<f64>() / homes.len() as f64;
                assert!((m.at(rep + x).0 - direct).abs() < 1e-18, "{set:?} at {x}");
            }
        }
        // Equally spaced rollers (all nine, or every third): nothing left at order 1.
        let all: Vec<f64> = (0..n).map(home).collect();
        assert!(r.mean_over(&all, 0.0).is_zero());
        assert!(r.mean_over(&[home(1), home(4), home(7)], home(1)).is_zero());
    }

    #[test]
    fn roller_error_mean_over_a_set() {
        let e = [
            RollerError {
                pitch_diameter_deviation: 2e-6,
                pitch_deviation: 1e-4,
            },
            RollerError {
                pitch_diameter_deviation: -1e-6,
                pitch_deviation: 0.0,
            },
        ];
        // Roller 3 is not listed: perfect.
        let m = RollerError::mean_over(&e, &[0, 1, 2]);
        assert!((m.pitch_diameter_deviation - 1e-6 / 3.0).abs() < 1e-20);
        assert!((m.pitch_deviation - 1e-4 / 3.0).abs() < 1e-18);
        assert!(RollerError::mean_over(&e, &[]).is_zero());
    }
}
