//! Every contact of the roller level, in the step order of the module documentation: geometry
//! (gaps and slips from the states), force law, generalized forces. The thread contacts take
//! the steps as functions of their own, one code path for the screw side and the nut side (the
//! side as data, [`ThreadSide`]): [`station_geometry`], [`flank_force`], [`add_station`] (and
//! [`engagement_factor`], [`add_engagement`] for the discrete engagement); their creep friction
//! ([`RollerTrain::thread_friction`]) and the gear meshes, journals and washers, a few lines
//! per step, take the three in one function per kind.
//! Each contact adds its force times the partial derivatives of its gap to the accumulators,
//! so the forces are exact gradients of the stored energy. The accumulation order is fixed
//! (threads, gears, journals per roller; washers per stage; the coupling last): floating-point
//! sums depend on it, and the restore and reference tests rely on bit-identical results.

use super::{
    body, roller, Acc, MemberState, RollerForces, RollerTrain, Stage, DRIVE_SLOT, NO_SLOT, TAU,
};
use super::{GearMesh, ThreadSideForces};
use crate::roller_screw::contact::{
    cbrt, creep, creep_steady, norm2, penalty_energy, sliding, Laws,
};
use crate::roller_screw::design::{LeadError, RadialRunout};
use crate::roller_screw::engagement::RidgeBounds;
use crate::roller_screw::flank::{SlipRow, SpinSlide};
use crate::roller_screw::plant::{v, x, PHI};
use crate::roller_screw::threads::SpringCurve;

/// Generalized forces on one roller's coordinates: orbit, spin, axial, skew, float, tilt.
#[derive(Default)]
struct RollerLoad {
    orbit: f64,
    spin: f64,
    axial: f64,
    skew: f64,
    float: f64,
    tilt: f64,
}

/// Reactions of one stage's rollers on screw, nut and cage (one roller's worth: scaled by
/// the stage weight at the end), and the stage's dissipated power and stored energy.
#[derive(Default)]
struct StageLoad {
    /// On the screw's and the nut's rotation ([`SCREW`], [`NUT`]).
    member_rotation: [f64; 2],
    /// On the screw's and the nut's axial position.
    member_axial: [f64; 2],
    cage_rotation: f64,
    cage_axial: f64,
    dissipation: f64,
    potential: f64,
}

/// Positions and rates of one roller, the orbit angle taken from its home position.
#[derive(Clone, Copy)]
struct Pose {
    /// Home orbit angle of the roller (the orbit angle `al` is taken from it) \[rad\].
    home: f64,
    al: f64,
    ald: f64,
    ps: f64,
    psd: f64,
    z: f64,
    zd: f64,
    ga: f64,
    gad: f64,
    e: f64,
    ed: f64,
    gr: f64,
    grd: f64,
    /// Quasi-static level (quasi_static.rs): the roller's displacements from its reference
    /// motion, orbit, spin, axial, skew, float, tilt (zero in the dynamic models), which
    /// stretch the creep from its anchor.
    dev: [f64; 6],
    /// Quasi-static level: the penetration over which a contact's damping sets in \[m\] (0: at
    /// once, the dynamic models), so that the forces are continuous in the roller's position.
    onset: f64,
}

/// The share of a contact's damping at penetration `pen` with onset `onset` (1 at once when
/// `onset` is 0): a smoothstep up to `onset`.
#[inline(always)]
fn onset_share(pen: f64, onset: f64) -> f64 {
    if onset > 0.0 && pen < onset {
        let s = pen / onset;
        s * s * (3.0 - 2.0 * s)
    } else {
        1.0
    }
}

impl Pose {
    #[inline(always)]
    fn read(y: &[f64], o: usize, home: f64) -> Pose {
        Pose {
            home,
            al: y[o + roller::ORBIT] - home,
            ald: y[o + roller::ORBIT_RATE],
            ps: y[o + roller::SPIN],
            psd: y[o + roller::SPIN_RATE],
            z: y[o + roller::AXIAL],
            zd: y[o + roller::AXIAL_RATE],
            ga: y[o + roller::SKEW],
            gad: y[o + roller::SKEW_RATE],
            e: y[o + roller::FLOAT],
            ed: y[o + roller::FLOAT_RATE],
            gr: y[o + roller::TILT],
            grd: y[o + roller::TILT_RATE],
            dev: [0.0; 6],
            onset: 0.0,
        }
    }
}

/// What a thread side of one roller is evaluated at: the roller's index, the frame, its pose,
/// the state (for the creep states), whether the energy and the outputs are asked for.
struct SideInputs<'a> {
    j: usize,
    frame: &'a Frame,
    pose: &'a Pose,
    y: &'a [f64],
    energy: bool,
    record: bool,
}

/// How a thread side's creep state enters (quasi_static.rs): the dynamic models integrate
/// the creep s itself; the quasi-static level holds its anchor, s = g - anchor with g the
/// tangential displacement the roller's deviations from its reference motion make at the
/// contact (so that the creep spring holds the massless roller).
#[derive(Clone, Copy, PartialEq)]
pub(super) enum CreepMode {
    /// The slots hold s; their rates are s'.
    Dynamic,
    /// The slots hold the anchor; their rates are the anchor's, -s' at the reference rates.
    Anchored,
    /// The creep law's steady state s' = 0 (contact.rs creep_steady); the slots are unused.
    Steady,
}

/// What the rollers of a stage touch: screw, nut, the cage's state.
#[derive(Clone, Copy)]
struct Frame {
    screw: MemberState,
    nut: MemberState,
    cage: [f64; body::LEN],
}

impl Frame {
    /// The member of thread side `index` ([`SCREW`], [`NUT`]).
    #[inline(always)]
    fn member(&self, index: usize) -> MemberState {
        if index == SCREW {
            self.screw
        } else {
            self.nut
        }
    }
}

/// Results of one evaluation of all contacts.
pub(super) struct ContactSums {
    /// Generalized force on the drive angle \[N m\].
    pub drive_q: f64,
    /// Dissipated power \[W\].
    pub dissipation: f64,
    /// Stored potential energy \[J\] (of the threads only when asked for).
    pub potential: f64,
}

impl RollerTrain<'_> {
    /// Evaluates all contacts. With `acc`, adds the generalized forces into the velocity slots
    /// of dy (accelerations are formed by the caller) and sets the creep rates; `forces`
    /// receives the per-roller forces when given; the thread energy is summed when `energy`.
    pub(super) fn contacts(
        &self,
        y: &[f64],
        omega: f64,
        mut acc: Option<&mut Acc>,
        mut forces: Option<&mut [Vec<RollerForces>]>,
        energy: bool,
    ) -> ContactSums {
        let mut sums = ContactSums {
            drive_q: 0.0,
            dissipation: 0.0,
            potential: 0.0,
        };
        // The per-roller outputs are formed only when asked for.
        let record = forces.is_some();
        for (i, st) in self.stages.iter().enumerate() {
            let c0 = self.stage_offset(i);
            let mut frame = Frame {
                screw: self.member(&st.screw, y, omega),
                nut: self.member(&st.nut, y, omega),
                cage: std::array::from_fn(|k| y[c0 + k]),
            };
            if let Some(m) = &self.member_springs[i] {
                self.member_spring(i, m, y, &mut frame, acc.as_deref_mut(), &mut sums);
            }
            let (curve_s, curve_n) = self.curves[i];
            let mut sides = [
                ThreadSide::of(st, SCREW, curve_s, &self.halves[i].0),
                ThreadSide::of(st, NUT, curve_n, &self.halves[i].1),
            ];
            if self.quasi.is_some() {
                // The gear side rolls: its creep holds the roller (anchored); the other side
                // slides and takes the creep law's steady state, or sticks (slow sliding:
                // anchored too, the orbit held as a displacement).
                let rolling = if st.gears.internal { NUT } else { SCREW };
                for side in sides.iter_mut() {
                    side.creep = if side.index == rolling || self.sticking {
                        CreepMode::Anchored
                    } else {
                        CreepMode::Steady
                    };
                }
            }
            let mut load = StageLoad::default();
            for j in 0..st.simulated {
                if self.only.is_some_and(|only| only != (i, j)) {
                    continue;
                }
                let o = self.roller_offset(i, j);
                let mut p = Pose::read(y, o, st.home_angle(j));
                if let Some(reference) = self.quasi {
                    p.dev = super::quasi_static::deviations(y, reference, o);
                    p.onset = super::quasi_static::DAMPING_ONSET;
                }
                let mut q = RollerLoad::default();
                let mut out = RollerForces::default();
                // The two sides written out, not a loop: each call then sees its side's
                // index, signs and inner body as constants.
                let at = SideInputs {
                    j,
                    frame: &frame,
                    pose: &p,
                    y,
                    energy,
                    record,
                };
                let k0 = o + roller::SCREW_CREEP;
                let rates = self.thread_side(&sides[SCREW], &at, k0, &mut q, &mut load, &mut out);
                if let Some(a) = acc.as_deref_mut() {
                    a.dy[k0] = rates[0];
                    a.dy[k0 + 1] = rates[1];
                }
                let k0 = o + roller::NUT_CREEP;
                let rates = self.thread_side(&sides[NUT], &at, k0, &mut q, &mut load, &mut out);
                if let Some(a) = acc.as_deref_mut() {
                    a.dy[k0] = rates[0];
                    a.dy[k0 + 1] = rates[1];
                }
                gear_meshes(st, j, &frame, &p, &mut q, &mut load, &mut out);
                journals(st, &self.laws, &frame, &p, &mut q, &mut load, &mut out);
                if let Some(a) = acc.as_deref_mut() {
                    a.dy[o + roller::FLOAT_RATE] += q.float;
                    a.dy[o + roller::TILT_RATE] += q.tilt;
                    a.dy[o + roller::ORBIT_RATE] += q.orbit;
                    a.dy[o + roller::SPIN_RATE] += q.spin;
                    a.dy[o + roller::AXIAL_RATE] += q.axial;
                    a.dy[o + roller::SKEW_RATE] += q.skew;
                }
                if let Some(fs) = forces.as_deref_mut() {
                    fs[i][j] = out;
                }
            }
            washers(st, &self.laws, &frame, &mut load);
            distribute(st, c0, &frame, &load, acc.as_deref_mut(), &mut sums);
        }
        if let Some(cp) = &self.coupling {
            // The two-stage coupling: hexagon torsion T = k (phi - th_2) + c (w - w_2), thrust
            // bearing F = k (x_0 - x_2) + c (v_0 - v_2).
            let c = self.coupling_offset();
            let (tw, twd) = (y[PHI] - y[c + body::ANGLE], omega - y[c + body::SPEED]);
            let (sq, sqd) = (
                y[x(0)] - y[c + body::POSITION],
                y[v(0)] - y[c + body::VELOCITY],
            );
            let torque = cp.hexagon_stiffness * tw + cp.hexagon_damping * twd;
            let push = cp.bearing_stiffness * sq + cp.bearing_damping * sqd;
            sums.dissipation += cp.hexagon_damping * twd * twd + cp.bearing_damping * sqd * sqd;
            sums.potential +=
                0.5 * (cp.hexagon_stiffness * tw * tw + cp.bearing_stiffness * sq * sq);
            sums.drive_q -= torque;
            if let Some(a) = acc {
                a.dy[c + body::SPEED] += torque;
                a.dy[v(0)] -= push;
                a.dy[c + body::VELOCITY] += push;
            }
        }
        sums
    }

    /// The long member's spring of stage i (member.rs): the engagement body at z_e on
    /// V = q^2 / (2 C(zeta)), q = z_e - z_b (z_b the member's own axial position, the support),
    /// zeta = z_t - z_b (z_t the translating member the rollers travel with), with the damper
    /// c q' in parallel (dissipating c q'^2). Generalized forces: -(q / C + c q') on z_e and
    /// the opposite on z_b; -dV/dzeta = q^2 C' / (2 C^2) on z_t, its opposite on z_b. The frame's supported member then takes the engagement body's axial
    /// position, velocity and slot, so the thread contacts act on the body.
    fn member_spring(
        &self,
        i: usize,
        m: &crate::roller_screw::member::MemberSpring,
        y: &[f64],
        frame: &mut Frame,
        acc: Option<&mut Acc>,
        sums: &mut ContactSums,
    ) {
        let st = &self.stages[i];
        let e = self.layout.engagement[i];
        let (base, carrier) = if st.carrier_is_nut {
            (&mut frame.screw, frame.nut)
        } else {
            (&mut frame.nut, frame.screw)
        };
        let q = y[e] - base.z;
        let rate = y[e + 1] - base.vz;
        let (c, dc) = m.compliance(carrier.z - base.z);
        let spring = q / c;
        let travel = 0.5 * spring * spring * dc;
        sums.potential += 0.5 * q * spring;
        sums.dissipation += m.damping * rate * rate;
        let force = spring + m.damping * rate;
        if let Some(a) = acc {
            a.dy[e + 1] -= force;
            if base.ax != NO_SLOT {
                a.dy[base.ax] += force - travel;
            }
            if carrier.ax != NO_SLOT {
                a.dy[carrier.ax] += travel;
            }
        }
        base.z = y[e];
        base.vz = y[e + 1];
        base.ax = e + 1;
    }

    /// One thread side of one roller: at two stations xi_h carrying the shares w_h of the
    /// elastic model's load distribution, both flanks as compression-only contacts,
    ///   x1 = u - rho - c/2, x2 = -u - rho - c/2, V = w_h (E(x1) + E(x2)),
    /// per station the geometry ([`station_geometry`]), the force law ([`flank_force`]) and
    /// the generalized forces ([`add_station`]); the discrete engagement scales V by
    /// kappa(phase) (engagement.rs, [`engagement_factor`], [`add_engagement`]); then the creep
    /// friction at the side's load centre ([`RollerTrain::thread_friction`]). Returns the
    /// creep state's rates.
    #[inline(always)]
    fn thread_side(
        &self,
        side: &ThreadSide,
        at: &SideInputs,
        k0: usize,
        q: &mut RollerLoad,
        load: &mut StageLoad,
        out: &mut RollerForces,
    ) -> [f64; 2] {
        let (j, f, p, energy) = (at.j, at.frame, at.pose, at.energy);
        let creep_state = [at.y[k0], at.y[k0 + 1]];
        let st = side.stage;
        let m = f.member(side.index);
        // The roller's own errors (design.rs RollerError), physics.md, Manufacturing errors.
        let rerr = st.roller_errors.get(j).copied().unwrap_or_default();
        let (kappa, dkappa) = engagement_factor(side, &m, p);
        let on = st.engagement.on;
        // The curve's energy only where it enters (the engagement's kappa') or is asked for.
        let with_energy = energy || dkappa != 0.0;
        let mut sums = SideSums::default();
        for &(wh0, xi) in side.stations.iter() {
            if wh0 <= 0.0 {
                continue;
            }
            let wh = if on { wh0 * kappa } else { wh0 };
            let g = station_geometry(side, &m, p, &rerr, xi);
            out.deflection += wh0 * g.u;
            let c_h = wh * st.thread_damping;
            let flanks = g.gaps.map(|[x, xd]| {
                flank_force(
                    side.curve,
                    wh,
                    c_h * onset_share(x, p.onset),
                    x,
                    xd,
                    with_energy,
                )
            });
            let weights = StationWeights {
                wh,
                wh0,
                xi,
                energy,
                with_energy,
            };
            add_station(side, &g, &flanks, &weights, &mut sums, q, load);
        }
        if dkappa != 0.0 {
            add_engagement(side, sums.curve_energy * dkappa, q, load);
        }
        let centre = sums.centre(side);
        let fr = self.thread_friction(side, &m, p, &centre, creep_state, q, load);
        if at.record {
            let (f1, f2, rows) = (fr.f1, fr.f2, &fr.rows);
            let on_roller = |c: fn(&SlipRow) -> f64| -(f1 * c(&rows[0]) + f2 * c(&rows[1]));
            let detail = ThreadSideForces {
                normal: centre.normal,
                flanks: [
                    sums.flank_normal[0] / side.axial_to_normal,
                    sums.flank_normal[1] / side.axial_to_normal,
                ],
                friction: [
                    on_roller(|r| r.float),
                    on_roller(|r| r.orbit) / st.orbit_radius(),
                    on_roller(|r| r.axial),
                ],
                spin_moment: fr.spin_moment,
                slip: fr.slip,
                creep: fr.state,
            };
            // The axial force on the roller: +sum over the screw side's flanks, - the nut
            // side's (du/dz = -1, +1).
            record_side(
                out,
                side.index,
                centre.normal,
                side.sign * sums.axial,
                norm2(fr.f1, fr.f2),
                detail,
            );
        }
        fr.rates
    }

    /// Friction of a thread side at its load centre (flank.rs): the sliding velocity of the
    /// roller against the member at the flanks' contact point, in the tangent plane (t1
    /// circumferential, t2 up the flank; the two flanks' geometry blended by their loads,
    /// `weight` on flank +1), drives the creep law (contact.rs), which relaxes over the
    /// rolling length; the spin about the normal, n_z (psi' - th_m'), and the sliding share
    /// the patch (Johnson's slide and spin, flank.rs): the creep force times phi_F(kappa),
    /// and the spin moment mu N a phi_M(kappa), kappa = |spin| a / (|v| + v_s), a the contact
    /// radius of one thread contact at the side's mean load per thread. Every component
    /// enters the roller's and the member's equations through the same coefficients that
    /// form the slip, so the friction dissipates exactly f . v + M spin.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn thread_friction(
        &self,
        side: &ThreadSide,
        m: &MemberState,
        p: &Pose,
        centre: &LoadCentre,
        creep_state: [f64; 2],
        q: &mut RollerLoad,
        load: &mut StageLoad,
    ) -> SideFriction {
        let st = side.stage;
        let (n_side, weight, xs) = (centre.normal, centre.weight, centre.station);
        let k = &st.flanks[side.index];
        let r_orb = st.orbit_radius();
        let rm = side.radius;
        let rr = st.roller_radius;
        let (w0, w1) = (weight, 1.0 - weight);
        let rows = [
            k[0].rows[0].blend(w0, &k[1].rows[0], w1),
            k[0].rows[1].blend(w0, &k[1].rows[1], w1),
        ];
        let n_z = w0 * k[0].normal_axial + w1 * k[1].normal_axial;
        let (orbit_rate, float_rate) = (p.ald + p.gad * xs / r_orb, p.ed + p.grd * xs);
        let slip = |r: &SlipRow| {
            r.float * float_rate
                + r.orbit * orbit_rate
                + r.spin * p.psd
                + r.axial * p.zd
                + r.member_rotation * m.omega
                + r.member_axial * m.vz
        };
        let (v1, v2) = (slip(&rows[0]), slip(&rows[1]));
        let roll = 0.5 * ((rm * (m.omega - p.ald)).abs() + (rr * (p.psd - p.ald)).abs());
        let (c1, c2, zd1, zd2, state) = match side.creep {
            CreepMode::Dynamic => {
                let (c1, c2, zd1, zd2) = creep(
                    &self.laws,
                    n_side,
                    creep_state[0],
                    creep_state[1],
                    v1,
                    v2,
                    roll,
                );
                (c1, c2, zd1, zd2, creep_state)
            }
            CreepMode::Anchored => {
                // s = g - anchor, g the tangential displacement of the roller's deviations
                // from its reference motion along the slip rows (the rows' rates applied to
                // the deviations, at the load centre xs); the anchor moves at -s'.
                // Along the loaded flank's rows (not the blend): the displacement must not
                // move with the flanks' load shares, which the deviations would amplify.
                let loaded = if weight >= 0.5 { &k[0] } else { &k[1] };
                let [d_orbit, d_spin, d_axial, d_skew, d_float, d_tilt] = p.dev;
                let g = |r: &SlipRow| {
                    r.float * (d_float + d_tilt * xs)
                        + r.orbit * (d_orbit + d_skew * xs / r_orb)
                        + r.spin * d_spin
                        + r.axial * d_axial
                };
                let (s1, s2) = (
                    g(&loaded.rows[0]) - creep_state[0],
                    g(&loaded.rows[1]) - creep_state[1],
                );
                let (c1, c2, zd1, zd2) = creep(&self.laws, n_side, s1, s2, v1, v2, roll);
                (c1, c2, -zd1, -zd2, [s1, s2])
            }
            CreepMode::Steady => {
                let (c1, c2) = creep_steady(&self.laws, n_side, v1, v2, roll);
                // The steady creep itself, F s0 / N.
                let to_s = if n_side > 0.0 {
                    self.laws.creep_length / n_side
                } else {
                    0.0
                };
                (c1, c2, 0.0, 0.0, [c1 * to_s, c2 * to_s])
            }
        };
        // Slide and spin share the patch: one contact's radius at the mean load per thread.
        let spin = n_z * (p.psd - m.omega);
        let a = st.spin_radius[side.index] * cbrt(n_side.max(0.0));
        let vs = self.laws.friction.static_velocity;
        let kappa = spin.abs() * a / (norm2(v1, v2) + vs);
        let (phi_f, phi_m) = side.spin_slide.at(kappa);
        let (f1, f2) = (c1 * phi_f, c2 * phi_f);
        let moment = self.laws.friction.coefficient(spin * a) * n_side * a * phi_m;
        load.dissipation += f1 * v1 + f2 * v2 + moment * spin;
        for (f, r) in [(f1, &rows[0]), (f2, &rows[1])] {
            q.float -= f * r.float;
            q.tilt -= f * r.float * xs;
            q.orbit -= f * r.orbit;
            q.skew -= f * r.orbit * xs / r_orb;
            q.spin -= f * r.spin;
            q.axial -= f * r.axial;
        }
        // The moment -M n on the roller, +M n on the member, about their axes: n_z M.
        q.spin -= moment * n_z;
        let member_rotation =
            -(f1 * rows[0].member_rotation + f2 * rows[1].member_rotation) + moment * n_z;
        let member_axial = -(f1 * rows[0].member_axial + f2 * rows[1].member_axial);
        load.member_rotation[side.index] += member_rotation;
        load.member_axial[side.index] += member_axial;
        SideFriction {
            f1,
            f2,
            rows,
            spin_moment: moment,
            slip: norm2(v1, v2),
            rates: [zd1, zd2],
            state,
        }
    }
}

/// Index of the screw side and of the nut side in a stage's per-side arrays (curves,
/// stations, lead errors, run-outs, flanks, spin radii) and in a stage load's member
/// reactions.
const SCREW: usize = 0;
/// See [`SCREW`].
const NUT: usize = 1;

/// One thread side of a stage as data, built once per stage evaluation ([`ThreadSide::of`]):
/// which member the rollers touch there, its sign conventions and its parameters, so that one
/// code path serves both sides.
#[derive(Clone, Copy)]
struct ThreadSide<'s> {
    /// The stage.
    stage: &'s Stage,
    /// [`SCREW`] or [`NUT`].
    index: usize,
    /// +1 on the screw side, -1 on the nut side (physics.md, Thread contacts): the member's
    /// lead error enters the approach u with it, the roller's pitch deviation against it, and
    /// the radial opening rho = sign (e + gamma_r xi) tan(beta) with it (an outward float
    /// opens the screw side, closes the nut side).
    sign: f64,
    /// Which of (member, roller) is the inner body of the thread pair (the screw inside the
    /// roller: 0; the roller inside the nut: 1): u = z_in - z_out + [L_in (a - th_in) - L_out
    /// (a - th_out)] / 2 pi.
    inner: usize,
    /// Signed lead of the member's thread \[m/rev\].
    lead: f64,
    /// Pitch radius of the member \[m\].
    radius: f64,
    /// Axial to normal force of the side, cos(beta) cos(lambda) \[-\].
    axial_to_normal: f64,
    /// The partial derivatives of the ideal threads' approach u.
    du: Partials,
    /// The side's per-roller spring curve (threads.rs).
    curve: &'s SpringCurve,
    /// The side's two stations: (share of the side's load, axial station xi \[m\]).
    stations: &'s [(f64, f64); 2],
    /// The engagement window's edges (engagement.rs), formed once per stage evaluation.
    bounds: RidgeBounds,
    /// The member's lead error and run-out on this side, None where they are zero (checked
    /// once per stage evaluation, not per station).
    lead_error: Option<LeadError>,
    runout: Option<RadialRunout>,
    /// The slide and spin table (flank.rs), looked up once per stage evaluation.
    spin_slide: &'static SpinSlide,
    /// How its creep state enters.
    creep: CreepMode,
}

/// Partial derivatives of a thread side's approach u along the roller's orbit angle alpha,
/// its spin psi, the member's angle th_m, the roller's axial position z and the member's z_m.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Partials {
    orbit: f64,
    spin: f64,
    member_rotation: f64,
    axial: f64,
    member_axial: f64,
}

impl<'s> ThreadSide<'s> {
    /// Side `index` of stage st with its curve and stations. The approach (kinematics.rs):
    ///   screw side: u_s = z_S - z + [L_s (a - th_S) - P_r (a - psi)] / 2pi,
    ///   nut side:   u_n = z - z_N + [P_r (a - psi) - L_n (a - th_N)] / 2pi,
    /// and its partial derivatives.
    #[inline(always)]
    fn of(
        st: &'s Stage,
        index: usize,
        curve: &'s SpringCurve,
        stations: &'s [(f64, f64); 2],
    ) -> ThreadSide<'s> {
        let (ls, ln, lr) = (st.screw_lead, st.nut_lead, st.roller_lead);
        let (sign, inner, lead, radius, axial_to_normal, du) = if index == SCREW {
            let du = Partials {
                orbit: (ls - lr) / TAU,
                spin: lr / TAU,
                member_rotation: -ls / TAU,
                axial: -1.0,
                member_axial: 1.0,
            };
            (1.0, 0, ls, st.screw_radius, st.screw_axial_to_normal, du)
        } else {
            let du = Partials {
                orbit: (lr - ln) / TAU,
                spin: -lr / TAU,
                member_rotation: ln / TAU,
                axial: 1.0,
                member_axial: -1.0,
            };
            (-1.0, 1, ln, st.nut_radius, st.nut_axial_to_normal, du)
        };
        ThreadSide {
            stage: st,
            index,
            sign,
            inner,
            lead,
            radius,
            axial_to_normal,
            du,
            curve,
            stations,
            bounds: st.engagement.bounds(),
            lead_error: Some(st.lead_errors[index]).filter(|e| !e.is_zero()),
            runout: Some(st.runouts[index]).filter(|r| !r.is_zero()),
            spin_slide: SpinSlide::get(),
            creep: CreepMode::Dynamic,
        }
    }
}

/// A threaded body of a thread pair: its axial position and helix angle with their rates,
/// and its signed lead.
#[derive(Clone, Copy)]
struct Helix {
    z: f64,
    vz: f64,
    angle: f64,
    rate: f64,
    lead: f64,
}

/// The geometry of one thread side at one station (step 1).
#[derive(Clone, Copy, Debug, PartialEq)]
struct StationGeometry {
    /// Axial approach u and its rate, with the lead errors and the pitch deviation \[m\], \[m/s\].
    u: f64,
    ud: f64,
    /// Radial opening rho of both flanks and its rate, with the radial interferences \[m\].
    rho: f64,
    rhod: f64,
    /// The partial derivatives of u (the lead errors' included).
    du: Partials,
    /// d rho / d alpha and d rho / d th_m (the run-out's) \[m/rad\].
    drho_da: f64,
    drho_dm: f64,
    /// Gap and gap rate of flank +1 and flank -1: u - rho - c/2, -u - rho - c/2 (closed when
    /// positive).
    gaps: [[f64; 2]; 2],
}

/// Step 1, the geometry of thread side `side` at station xi: u the axial approach of the
/// thread phases (kinematics.rs, [`ThreadSide::of`]) with a = alpha + gamma_t xi / R, the
/// member's lead error and the roller's pitch deviation; rho = sign (e + gamma_r xi) tan(beta)
/// the radial opening, closed by the roller's pitch radius deviation and the member's
/// run-out.
#[inline(always)]
fn station_geometry(
    side: &ThreadSide,
    m: &MemberState,
    p: &Pose,
    rerr: &crate::roller_screw::design::RollerError,
    xi: f64,
) -> StationGeometry {
    let st = side.stage;
    let r_orb = st.orbit_radius();
    let tb = st.tan_beta;
    let rho_sign = side.sign;
    let a = p.al + p.ga * xi / r_orb;
    let ad = p.ald + p.gad * xi / r_orb;
    let bodies = [
        Helix {
            z: m.z,
            vz: m.vz,
            angle: m.theta,
            rate: m.omega,
            lead: side.lead,
        },
        Helix {
            z: p.z,
            vz: p.zd,
            angle: p.ps,
            rate: p.psd,
            lead: st.roller_lead,
        },
    ];
    let (hi, ho) = (bodies[side.inner], bodies[1 - side.inner]);
    let u = hi.z - ho.z + (hi.lead * (a - hi.angle) - ho.lead * (a - ho.angle)) / TAU;
    let ud = hi.vz - ho.vz + (hi.lead * (ad - hi.rate) - ho.lead * (ad - ho.rate)) / TAU;
    // Lead errors of the member's thread (design.rs LeadError): the flank lies off by
    // e(chi, zeta) at the contact's material angle chi = a - th_m and axial position
    // zeta = z + xi - z_m; the screw's enters u_s as +e, the nut's u_n as -e.
    let d = side.du;
    let (u, ud, du) = if let Some(err) = &side.lead_error {
        let sigma = side.sign;
        let (e, e_chi, e_zeta) = err.at(p.home + a - m.theta, p.z + xi - m.z);
        (
            u + sigma * e,
            ud + sigma * (e_chi * (ad - m.omega) + e_zeta * (p.zd - m.vz)),
            Partials {
                orbit: d.orbit + sigma * e_chi,
                spin: d.spin,
                member_rotation: d.member_rotation - sigma * e_chi,
                axial: d.axial + sigma * e_zeta,
                member_axial: d.member_axial - sigma * e_zeta,
            },
        )
    } else {
        (u, ud, d)
    };
    // Pitch deviation of the roller: its flank at station xi lies axially off by
    // eps xi, which enters u_s as -eps xi and u_n as +eps xi (like the roller's z).
    let u = u - rho_sign * rerr.pitch_deviation * xi;
    let rho = rho_sign * (p.e + p.gr * xi) * tb;
    let rhod = rho_sign * (p.ed + p.grd * xi) * tb;
    // Radial interference of the flanks: the roller's pitch radius deviation d_d / 2 and
    // the member surface's run-out towards the roller (design.rs RadialRunout), +delta_r for
    // the screw, -delta_r for the nut, at the contact's material angle chi = home + a - th_m;
    // each closes both flanks by its radial amount times tan(beta), as the float e does.
    let (rho, rhod, drho_da, drho_dm) = if let Some(runout) = &side.runout {
        let (dr, dr_chi) = runout.at(p.home + a - m.theta);
        let c = tb * (0.5 * rerr.pitch_diameter_deviation + rho_sign * dr);
        // d rho / d chi; chi grows with a and falls with th_m.
        let k = -tb * rho_sign * dr_chi;
        (rho - c, rhod + k * (ad - m.omega), k, -k)
    } else {
        let c = tb * 0.5 * rerr.pitch_diameter_deviation;
        (rho - c, rhod, 0.0, 0.0)
    };
    let half_c = 0.5 * st.thread_clearance;
    StationGeometry {
        u,
        ud,
        rho,
        rhod,
        du,
        drho_da,
        drho_dm,
        gaps: [
            [u - rho - half_c, ud - rhod],
            [-u - rho - half_c, -ud - rhod],
        ],
    }
}

/// The discrete engagement (engagement.rs) of a thread side: the phase of the member's helix
/// at the roller's orbit angle in the roller's frame, phase = (z_m - z) + L_m (home + alpha -
/// th_m) / 2 pi, scales the side's stiffness by kappa(phase); V = kappa sum_h w_h E(x), so
/// the generalized forces take kappa times the curve's plus -E kappa' dphase/dq
/// ([`add_engagement`]). Returns (kappa, kappa'), (1, 0) without discrete engagement.
#[inline(always)]
fn engagement_factor(side: &ThreadSide, m: &MemberState, p: &Pose) -> (f64, f64) {
    let st = side.stage;
    let lm = side.lead;
    let eng = &st.engagement;
    if eng.on {
        let phase = m.z - p.z + lm * (p.home + p.al - m.theta) / TAU;
        eng.mean_factor_within(phase, &st.phase_offsets[side.index], &side.bounds)
    } else {
        (1.0, 0.0)
    }
}

/// Step 2, the force law of one flank at one station.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct FlankForce {
    /// Whether the gap has closed (x > 0); an open flank's fields are all zero.
    closed: bool,
    /// Elastic normal force w E(x)' \[N\] (E the side's spring curve).
    elastic: f64,
    /// With the damping, w E(x)' + c_h x' \[N\].
    total: f64,
    /// Energy E(x) of the curve (unscaled), 0 unless with energy \[J\].
    energy: f64,
    /// Power the damping dissipates, c_h x'^2 \[W\].
    dissipation: f64,
}

/// Step 2: the flank at gap x (rate xd) as a compression-only contact on the side's spring
/// curve scaled by its share w, with the damping c_h in parallel; the curve's energy from the
/// force's segment lookup when `with_energy`.
#[inline(always)]
fn flank_force(
    curve: &SpringCurve,
    w: f64,
    c_h: f64,
    x: f64,
    xd: f64,
    with_energy: bool,
) -> FlankForce {
    if x > 0.0 {
        let (fx, e) = if with_energy {
            curve.force_energy(x)
        } else {
            (curve.force(x).0, 0.0)
        };
        let fe = w * fx;
        FlankForce {
            closed: true,
            elastic: fe,
            total: fe + c_h * xd,
            energy: e,
            dissipation: c_h * xd * xd,
        }
    } else {
        FlankForce::default()
    }
}

/// What a station's forces are weighted with: the load share w_h with (wh) and without (wh0)
/// the engagement factor, the station xi \[m\], whether the energy is asked for and whether
/// the curve's energy was formed.
struct StationWeights {
    wh: f64,
    wh0: f64,
    xi: f64,
    energy: bool,
    with_energy: bool,
}

/// Sums of one thread side over its stations.
#[derive(Default)]
struct SideSums {
    /// sum w_h0 E(x) over the closed flanks (for the engagement's kappa' term) \[J\].
    curve_energy: f64,
    /// Elastic axial force of both flanks, sum over flanks of f_e \[N\].
    normal: f64,
    /// Signed: flank +1 minus flank -1 \[N\].
    axial: f64,
    /// sum f_e xi (the load centre's moment) \[N m\].
    station_n: f64,
    /// Elastic axial force of flank +1 and of flank -1 \[N\].
    flank_normal: [f64; 2],
}

/// Where a thread side's load acts: its normal force \[N\], the share of flank +1 in it \[-\]
/// (1 without load) and the load centre's station xs \[m\] (0 without load).
struct LoadCentre {
    normal: f64,
    weight: f64,
    station: f64,
}

impl SideSums {
    /// The side's normal force (the axial one over cos(beta) cos(lambda)), flank +1's share
    /// and its load centre.
    fn centre(&self, side: &ThreadSide) -> LoadCentre {
        let normal = self.normal;
        LoadCentre {
            normal: normal / side.axial_to_normal,
            weight: if normal > 0.0 {
                self.flank_normal[0] / normal
            } else {
                1.0
            },
            station: if normal > 0.0 {
                self.station_n / normal
            } else {
                0.0
            },
        }
    }
}

/// Step 3 for one station: the flanks' forces into the side's sums and the stage's energy
/// and dissipation, and as generalized forces Q = -f_ax du/dq + f_rad drho/dq (f_ax = f_1 -
/// f_2 along u, f_rad = f_1 + f_2 against rho) onto the roller and the member.
#[inline(always)]
fn add_station(
    side: &ThreadSide,
    g: &StationGeometry,
    flanks: &[FlankForce; 2],
    w: &StationWeights,
    sums: &mut SideSums,
    q: &mut RollerLoad,
    load: &mut StageLoad,
) {
    let st = side.stage;
    let r_orb = st.orbit_radius();
    let tb = st.tan_beta;
    let xi = w.xi;
    let mut f_ax = 0.0;
    let mut f_rad = 0.0;
    for (fl, (sg, ff)) in [1.0, -1.0].iter().zip(flanks).enumerate() {
        if !ff.closed {
            continue;
        }
        let fe = ff.elastic;
        sums.flank_normal[fl] += fe;
        if w.with_energy {
            if w.energy {
                load.potential += w.wh * ff.energy;
            }
            sums.curve_energy += w.wh0 * ff.energy;
        }
        load.dissipation += ff.dissipation;
        f_ax += sg * ff.total;
        f_rad += ff.total;
        sums.normal += fe;
        sums.axial += sg * fe;
        sums.station_n += fe * xi;
    }
    let du = &g.du;
    q.orbit -= f_ax * du.orbit;
    q.skew -= f_ax * du.orbit * xi / r_orb;
    q.spin -= f_ax * du.spin;
    q.axial -= f_ax * du.axial;
    let q_rot = -f_ax * du.member_rotation + f_rad * g.drho_dm;
    let q_ax = -f_ax * du.member_axial;
    load.member_rotation[side.index] += q_rot;
    load.member_axial[side.index] += q_ax;
    let rho_sign = side.sign;
    q.float += f_rad * rho_sign * tb;
    q.tilt += f_rad * rho_sign * tb * xi;
    if g.drho_da != 0.0 {
        q.orbit += f_rad * g.drho_da;
        q.skew += f_rad * g.drho_da * xi / r_orb;
    }
}

/// Step 3 for the discrete engagement: -E kappa' dphase/dq (g = E kappa'), dphase/d(alpha) =
/// L_m / 2 pi, d/d(th_m) = -L_m / 2 pi, d/dz = -1, d/dz_m = +1.
#[inline(always)]
fn add_engagement(side: &ThreadSide, g: f64, q: &mut RollerLoad, load: &mut StageLoad) {
    let lm = side.lead;
    q.orbit -= g * lm / TAU;
    q.axial += g;
    load.member_rotation[side.index] += g * lm / TAU;
    load.member_axial[side.index] -= g;
}

/// A thread side's outputs into the roller's forces: the normal force, the axial force on
/// the roller, the friction force's magnitude and the detail.
fn record_side(
    out: &mut RollerForces,
    index: usize,
    normal: f64,
    axial: f64,
    friction: f64,
    detail: ThreadSideForces,
) {
    let (n, a, fr, d) = if index == SCREW {
        (
            &mut out.screw_contact,
            &mut out.screw_axial,
            &mut out.screw_friction,
            &mut out.screw,
        )
    } else {
        (
            &mut out.nut_contact,
            &mut out.nut_axial,
            &mut out.nut_friction,
            &mut out.nut,
        )
    };
    *n = normal;
    *a = axial;
    *fr = friction;
    *d = detail;
}

/// What a thread side's friction returns: the creep forces along t1, t2 \[N\], the blended
/// slip rows they act through (for the friction force on the roller in the outputs), the spin
/// moment \[N m\], the sliding speed \[m/s\], the creep state's rates.
struct SideFriction {
    f1: f64,
    f2: f64,
    rows: [SlipRow; 2],
    spin_moment: f64,
    slip: f64,
    rates: [f64; 2],
    /// The creep state s the force came from \[m\] (the quasi-static level's anchored or
    /// steady one too).
    state: [f64; 2],
}

/// The mesh phase of simulated roller j (mesh periods: z_R (psi - alpha) / 2 pi plus the
/// roller's offset, the argument of the mesh stiffness k(phase)), its rate, and the gears'
/// transmission-error excitation e(phase) with de/dphase (gear.rs MeshErrors).
#[derive(Clone, Copy)]
struct MeshPhase {
    phase: f64,
    phase_rate: f64,
    err: f64,
    derr: f64,
}

#[inline(always)]
fn mesh_phase(st: &Stage, j: usize, p: &Pose) -> MeshPhase {
    let g = &st.gears;
    let phase = g.roller_teeth * (p.ps - p.al) / TAU + st.mesh_offset(j);
    let phase_rate = g.roller_teeth * (p.psd - p.ald) / TAU;
    let (err, derr) = g.errors.at(
        phase,
        g.stiffness.contact_ratio,
        g.transition,
        st.mesh_tooth_offset(j),
    );
    MeshPhase {
        phase,
        phase_rate,
        err,
        derr,
    }
}

/// The mesh at axial station xi of a roller end (seed 000's relative displacement on the line
/// of action): delta = r_bG (th_G - a_k) + kappa r_br (psi - a_k) + e(phase), a_k = alpha +
/// gamma_t xi / R, and its rate; the half backlash b = b_0 + kappa sin(phi) (e + gamma_r xi)
/// the centre distance leaves, and its rate. kappa = +1 external (screw gear), -1 internal
/// (ring gear). Returns (delta, delta', b, b').
#[inline(always)]
fn mesh_end(st: &Stage, mate: &MemberState, p: &Pose, m: &MeshPhase, xi: f64) -> [f64; 4] {
    let g = &st.gears;
    let r_orb = st.orbit_radius();
    let kappa = if g.internal { -1.0 } else { 1.0 };
    let (rbg, rbr) = (g.mating_base_radius, g.roller_base_radius);
    let a_k = p.al + p.ga * xi / r_orb;
    let ad_k = p.ald + p.gad * xi / r_orb;
    let d = rbg * (mate.theta - a_k) + kappa * rbr * (p.ps - a_k) + m.err;
    let dd = rbg * (mate.omega - ad_k) + kappa * rbr * (p.psd - ad_k) + m.derr * m.phase_rate;
    let sb_g = kappa * g.sin_pressure_angle;
    let b = g.half_backlash + sb_g * (p.e + p.gr * xi);
    let bd = sb_g * (p.ed + p.grd * xi);
    [d, dd, b, bd]
}

impl RollerTrain<'_> {
    /// The gear meshes' outputs of every simulated roller at the state y (the outputs path:
    /// the right-hand side never forms them), into `forces[i][j].mesh`: at each roller end the
    /// mesh displacement over the half backlash the centre distance leaves, x = delta / b (so
    /// that the flanks close at x = +-1, positive past +1 where gearForceLeft/Right is
    /// positive), and its rate x' = (delta' - x b') / b \[1/s\], both 0 where b <= 0 (no
    /// backlash, or the centre distance has closed it); and the mesh phase 2 pi frac(s phase),
    /// s = +1 with screw gears, -1 with ring gears (the seeds' sign of the spin relative to
    /// the carrier), so that it advances for forward drive (both ends share it).
    pub(super) fn gear_mesh_outputs(
        &self,
        y: &[f64],
        omega: f64,
        forces: &mut [Vec<RollerForces>],
    ) {
        for (i, st) in self.stages.iter().enumerate() {
            let g = &st.gears;
            let mate = self.member(if g.internal { &st.nut } else { &st.screw }, y, omega);
            let sign = st.spin_sign();
            let Some(fs) = forces.get_mut(i) else {
                continue;
            };
            for (j, f) in fs.iter_mut().enumerate().take(st.simulated) {
                let p = Pose::read(y, self.roller_offset(i, j), st.home_angle(j));
                let mp = mesh_phase(st, j, &p);
                let mut out = GearMesh::default();
                for (side, xi) in [(0usize, -g.station), (1, g.station)] {
                    let [d, dd, b, bd] = mesh_end(st, &mate, &p, &mp, xi);
                    if b > 0.0 {
                        // x = delta / b, x' = delta' / b - delta b' / b^2.
                        let x = d / b;
                        out.transmission_error[side] = x;
                        out.transmission_error_rate[side] = (dd - x * bd) / b;
                    }
                }
                let cycles = sign * mp.phase;
                let phase = TAU * (cycles - crate::roller_screw::exact::floor(cycles));
                out.phase = if phase < TAU { phase } else { 0.0 };
                f.mesh = out;
            }
        }
    }
}

/// The synchronizing gears at both roller ends ([`mesh_end`]): penetration g = |delta| - b(e)
/// with the half backlash changed by the centre distance; force k(phase) g + c g' (seed 000's
/// mesh, gear.rs), plus seed 000's meshing impact, on each flank whose gap has closed.
#[inline(always)]
fn gear_meshes(
    st: &Stage,
    j: usize,
    f: &Frame,
    p: &Pose,
    q: &mut RollerLoad,
    load: &mut StageLoad,
    out: &mut RollerForces,
) {
    let g = &st.gears;
    let mate = if g.internal { f.nut } else { f.screw };
    let r_orb = st.orbit_radius();
    let kappa = if g.internal { -1.0 } else { 1.0 };
    let (rbg, rbr) = (g.mating_base_radius, g.roller_base_radius);
    // The gears' transmission-error excitation e(phase) (gear.rs MeshErrors), added to the
    // mesh displacement; its phase derivative enters the rate and the generalized forces.
    let mp = mesh_phase(st, j, p);
    let (phase, phase_rate, derr) = (mp.phase, mp.phase_rate, mp.derr);
    let (k, dk) = g.stiffness.smooth(phase, g.transition);
    // de/dq: dphase/dpsi = z_R / 2 pi, dphase/dalpha = -z_R / 2 pi.
    let derr_q = derr * g.roller_teeth / TAU;
    for (side, xi) in [(0usize, -g.station), (1, g.station)] {
        let [d, dd, b, bd] = mesh_end(st, &mate, p, &mp, xi);
        let sb_g = kappa * g.sin_pressure_angle;
        // Each flank a compression-only contact, pen = +-delta - b: with backlash at most one
        // is closed; once the centre distance has closed the backlash (b < 0) both are, and the
        // mesh force stays continuous through delta = 0 (one flank only would flip it there).
        let mut flank_force = 0.0;
        for sd in [1.0f64, -1.0] {
            let pen = sd * d - b;
            if pen <= 0.0 {
                continue;
            }
            let pend = sd * dd - bd;
            let damp = onset_share(pen, p.onset) * g.damping * pend;
            let impact = if g.impact_peak > 0.0 || g.impact_peak_per_rate > 0.0 {
                let rate = phase_rate.abs();
                let tau = (phase - crate::roller_screw::exact::floor(phase)) / rate.max(1e-300);
                // The grade's impact velocity grows with the mesh rate: v_m = c_v rate.
                let peak = g.impact_peak + g.impact_peak_per_rate * rate;
                crate::roller_screw::gear::impact_pulse(peak, g.impact_duration, tau)
            } else {
                0.0
            };
            let fg = k * pen + damp + impact;
            load.potential += 0.5 * k * pen * pen;
            // Work of the damping and of the impact pulse (which may feed energy in).
            load.dissipation += (damp + impact) * pend;
            // Q = -fg dg/dq - (k'/2) g^2 dphase/dq; dg/dq = sd ddelta/dq - db/dq
            let dd_da = -(rbg + kappa * rbr);
            let e_phase = 0.5 * dk * pen * pen * g.roller_teeth / TAU;
            q.orbit -= fg * sd * (dd_da - derr_q) - e_phase;
            q.skew -= fg * sd * dd_da * xi / r_orb;
            q.spin -= fg * sd * (kappa * rbr + derr_q) + e_phase;
            q.float += fg * sb_g;
            q.tilt += fg * sb_g * xi;
            if g.internal {
                load.member_rotation[NUT] -= fg * sd * rbg;
            } else {
                load.member_rotation[SCREW] -= fg * sd * rbg;
            }
            flank_force += fg * sd;
        }
        out.gear[side] = flank_force;
    }
}

/// The journals in the cage holes: offset of the journal centre from the hole's, radial
/// e + gamma_r xi and tangential R (alpha - th_C) + gamma_t xi, radial clearance; seed 001's
/// penalty law on |d| - clearance, the sliding friction law on the journal's spin and axial
/// slip against the hole.
#[inline(always)]
fn journals(
    st: &Stage,
    laws: &Laws,
    f: &Frame,
    p: &Pose,
    q: &mut RollerLoad,
    load: &mut StageLoad,
    out: &mut RollerForces,
) {
    let r_orb = st.orbit_radius();
    let (th_c, om_c, vz_c) = (
        f.cage[body::ANGLE],
        f.cage[body::SPEED],
        f.cage[body::VELOCITY],
    );
    for (side, xi) in [(0usize, -st.journal_station), (1, st.journal_station)] {
        let dr_ = p.e + p.gr * xi;
        let dt_ = r_orb * (p.al - th_c) + p.ga * xi;
        let drd = p.ed + p.grd * xi;
        let dtd = r_orb * (p.ald - om_c) + p.gad * xi;
        let dist = norm2(dr_, dt_);
        let pen = dist - st.journal_clearance;
        if pen > 0.0 {
            let (nr, nt) = (dr_ / dist, dt_ / dist);
            let rate = nr * drd + nt * dtd;
            let (fj, en, damp) = penalty_energy(&laws.penalty, pen, rate);
            load.potential += en;
            load.dissipation += damp * rate;
            // Q = -fj d|d|/dq
            q.float -= fj * nr;
            q.tilt -= fj * nr * xi;
            q.orbit -= fj * nt * r_orb;
            load.cage_rotation += fj * nt * r_orb;
            q.skew -= fj * nt * xi;
            out.journal[side] = fj;
            // Friction: slip (r_j (psi' - th_C'), z' - z_C').
            let v1 = st.journal_radius * (p.psd - om_c);
            let v2 = p.zd - vz_c;
            let (f1, f2) = sliding(&laws.friction, fj, v1, v2);
            load.dissipation += f1 * v1 + f2 * v2;
            q.spin -= f1 * st.journal_radius;
            load.cage_rotation += f1 * st.journal_radius;
            q.axial -= f2;
            load.cage_axial += f2;
        }
    }
}

/// The cage faces against the washers on the carrier member (axial gap washerClearance each
/// side): penalty law, friction on the relative turning. One cage per stage, so its forces
/// are divided by the stage weight that later scales the whole stage load.
#[inline(always)]
fn washers(st: &Stage, laws: &Laws, f: &Frame, load: &mut StageLoad) {
    let carrier = if st.carrier_is_nut { f.nut } else { f.screw };
    let w = st.weight();
    let (z_c, om_c, vz_c) = (
        f.cage[body::POSITION],
        f.cage[body::SPEED],
        f.cage[body::VELOCITY],
    );
    for sgn in [-1.0f64, 1.0] {
        let pen = sgn * (z_c - carrier.z) - st.washer_clearance;
        if pen > 0.0 {
            let rate = sgn * (vz_c - carrier.vz);
            let (fw, e, damp) = penalty_energy(&laws.penalty, pen, rate);
            load.potential += e / w;
            load.dissipation += damp * rate / w;
            load.cage_axial -= fw * sgn / w;
            if st.carrier_is_nut {
                load.member_axial[NUT] += fw * sgn / w;
            } else {
                load.member_axial[SCREW] += fw * sgn / w;
            }
            let vs = st.washer_radius * (om_c - carrier.omega);
            let (f1, _) = sliding(&laws.friction, fw, vs, 0.0);
            load.dissipation += f1 * vs / w;
            load.cage_rotation -= f1 * st.washer_radius / w;
            if st.carrier_is_nut {
                load.member_rotation[NUT] += f1 * st.washer_radius / w;
            } else {
                load.member_rotation[SCREW] += f1 * st.washer_radius / w;
            }
        }
    }
}

/// The stage's reactions, scaled by its weight (a representative roller counts rollerCount
/// times), onto the cage, the members' slots and the drive.
#[inline(always)]
fn distribute(
    st: &Stage,
    c0: usize,
    f: &Frame,
    load: &StageLoad,
    acc: Option<&mut Acc>,
    sums: &mut ContactSums,
) {
    let w = st.weight();
    sums.dissipation += w * load.dissipation;
    sums.potential += w * load.potential;
    let members = [
        (
            f.screw,
            load.member_rotation[SCREW],
            load.member_axial[SCREW],
        ),
        (f.nut, load.member_rotation[NUT], load.member_axial[NUT]),
    ];
    if let Some(a) = acc {
        a.dy[c0 + body::SPEED] += w * load.cage_rotation;
        a.dy[c0 + body::VELOCITY] += w * load.cage_axial;
        for (m, q_rot, q_ax) in members {
            match m.rot {
                DRIVE_SLOT => sums.drive_q += w * q_rot,
                NO_SLOT => {}
                k => a.dy[k] += w * q_rot,
            }
            if m.ax != NO_SLOT {
                a.dy[m.ax] += w * q_ax;
            }
        }
    } else {
        for (m, q_rot, _) in members {
            if m.rot == DRIVE_SLOT {
                sums.drive_q += w * q_rot;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Axial, RollerLayout, Rotation};
    use super::*;
    use crate::roller_screw::design::{LeadError, RadialRunout, RollerError};
    use crate::roller_screw::threads::StageElastic;
    use approx::assert_relative_eq;

    /// Seed 001's inverted design's roller-level stage, every roller simulated, with the
    /// standard layout (left-hand threads throughout).
    fn stage() -> Stage {
        let (d, mat) = crate::roller_screw::envelope::tests::inverted();
        let el = StageElastic::build(&d, &mat).unwrap();
        let lay = RollerLayout::standard(Rotation::Drive, Axial::Fixed, Axial::Member(0));
        Stage::build(&d, &lay, &el, true, mat.density, 0.05)
    }

    const STATIONS: [(f64, f64); 2] = [(0.5, -2e-3), (0.5, 2e-3)];

    fn pose() -> Pose {
        Pose {
            home: 0.3,
            al: 0.02,
            ald: 1.5,
            ps: -0.07,
            psd: -4.0,
            z: 3e-6,
            zd: 1e-4,
            ga: 1e-4,
            gad: 2e-3,
            e: 1e-6,
            ed: 3e-5,
            gr: 2e-4,
            grd: -1e-3,
            dev: [0.0; 6],
            onset: 0.0,
        }
    }

    fn member() -> MemberState {
        MemberState {
            theta: 0.11,
            omega: 2.5,
            z: -1e-6,
            vz: 5e-5,
            rot: DRIVE_SLOT,
            ax: NO_SLOT,
        }
    }

    #[test]
    fn approach_and_opening_are_the_hand_formulas_at_simple_poses() {
        let st = stage();
        let curve = SpringCurve::linear(1e8);
        let lr = st.roller_lead;
        let rest = Pose {
            home: 0.0,
            al: 0.0,
            ald: 0.0,
            ps: 0.0,
            psd: 0.0,
            z: 0.0,
            zd: 0.0,
            ga: 0.0,
            gad: 0.0,
            e: 0.0,
            ed: 0.0,
            gr: 0.0,
            grd: 0.0,
            dev: [0.0; 6],
            onset: 0.0,
        };
        let fixed = MemberState::default();
        let perfect = RollerError::default();
        // The roller a quarter turn about its own axis and 2 um up, floated 1 um outward:
        // u_s = -z + P_r psi / 2 pi, u_n = z - P_r psi / 2 pi; rho = +-e tan(beta).
        let p = Pose {
            ps: TAU / 4.0,
            z: 2e-6,
            e: 1e-6,
            ..rest
        };
        let tb = st.tan_beta;
        for (index, sign) in [(SCREW, 1.0), (NUT, -1.0)] {
            let side = ThreadSide::of(&st, index, &curve, &STATIONS);
            let g = station_geometry(&side, &fixed, &p, &perfect, 0.0);
            assert_relative_eq!(g.u, sign * (-2e-6 + lr / 4.0), max_relative = 1e-12);
            assert_relative_eq!(g.rho, sign * 1e-6 * tb, max_relative = 1e-12);
            assert_eq!([g.ud, g.rhod], [0.0, 0.0]);
            // No clearance in this design: the flanks' gaps are +-u - rho.
            assert_eq!(g.gaps[0][0], g.u - g.rho);
            assert_eq!(g.gaps[1][0], -g.u - g.rho);
        }
        // The member a quarter turn: u_s = -L_s / 4, u_n = +L_n / 4.
        let turned = MemberState {
            theta: TAU / 4.0,
            ..fixed
        };
        let s = ThreadSide::of(&st, SCREW, &curve, &STATIONS);
        let n = ThreadSide::of(&st, NUT, &curve, &STATIONS);
        let us = station_geometry(&s, &turned, &rest, &perfect, 0.0).u;
        let un = station_geometry(&n, &turned, &rest, &perfect, 0.0).u;
        assert_relative_eq!(us, -st.screw_lead / 4.0, max_relative = 1e-12);
        assert_relative_eq!(un, st.nut_lead / 4.0, max_relative = 1e-12);
    }

    /// u and rho at the pose moved along one coordinate: (which, step).
    fn moved(p: &Pose, m: &MemberState, which: usize, h: f64) -> (Pose, MemberState) {
        let (mut p, mut m) = (*p, *m);
        match which {
            0 => p.al += h,
            1 => p.ps += h,
            2 => m.theta += h,
            3 => p.z += h,
            4 => m.z += h,
            5 => p.ga += h,
            6 => p.e += h,
            _ => p.gr += h,
        }
        (p, m)
    }

    #[test]
    fn partials_and_rates_of_the_geometry_are_its_derivatives() {
        let mut st = stage();
        let curve = SpringCurve::linear(1e8);
        let rerr = RollerError {
            pitch_diameter_deviation: 2e-6,
            pitch_deviation: 1e-4,
        };
        let (p, m) = (pose(), member());
        let xi = 1.5e-3;
        for errors in [false, true] {
            if errors {
                st.lead_errors = [
                    LeadError {
                        deviation: 1e-4,
                        amplitude: 3e-6,
                        order: 2,
                        phase: 0.4,
                    },
                    LeadError {
                        deviation: -5e-5,
                        amplitude: 2e-6,
                        order: 1,
                        phase: -1.0,
                    },
                ];
                st.runouts = [
                    RadialRunout {
                        eccentricity: 4e-6,
                        phase: 0.2,
                    },
                    RadialRunout {
                        eccentricity: 3e-6,
                        phase: 2.0,
                    },
                ];
            }
            for index in [SCREW, NUT] {
                let side = ThreadSide::of(&st, index, &curve, &STATIONS);
                let g = station_geometry(&side, &m, &p, &rerr, xi);
                let r_orb = st.orbit_radius();
                // d/dq of (u, rho) by central differences, against the partials (their
                // truncation and round-off errors far below the tolerance).
                let fd = |which: usize, h: f64| {
                    let (pp, mp) = moved(&p, &m, which, h);
                    let (pm, mm) = moved(&p, &m, which, -h);
                    let a = station_geometry(&side, &mp, &pp, &rerr, xi);
                    let b = station_geometry(&side, &mm, &pm, &rerr, xi);
                    ((a.u - b.u) / (2.0 * h), (a.rho - b.rho) / (2.0 * h))
                };
                let tb = st.tan_beta;
                let expect = [
                    (g.du.orbit, g.drho_da),
                    (g.du.spin, 0.0),
                    (g.du.member_rotation, g.drho_dm),
                    (g.du.axial, 0.0),
                    (g.du.member_axial, 0.0),
                    (g.du.orbit * xi / r_orb, g.drho_da * xi / r_orb),
                    (0.0, side.sign * tb),
                    (0.0, side.sign * tb * xi),
                ];
                for (which, &(du, drho)) in expect.iter().enumerate() {
                    let h = if which == 3 || which == 4 || which == 6 {
                        1e-8
                    } else {
                        1e-6
                    };
                    let (u_q, rho_q) = fd(which, h);
                    let what = format!("side {index}, errors {errors}, coordinate {which}");
                    assert!(
                        (u_q - du).abs() <= 1e-6 * du.abs() + 1e-10,
                        "u: {what}: {u_q} vs {du}"
                    );
                    assert!(
                        (rho_q - drho).abs() <= 1e-6 * drho.abs() + 1e-10,
                        "rho: {what}: {rho_q} vs {drho}"
                    );
                }
                // The rates are the partials times the coordinates' rates (chain rule).
                let ud = g.du.orbit * (p.ald + p.gad * xi / r_orb)
                    + g.du.spin * p.psd
                    + g.du.member_rotation * m.omega
                    + g.du.axial * p.zd
                    + g.du.member_axial * m.vz;
                let rhod = g.drho_da * (p.ald + p.gad * xi / r_orb)
                    + g.drho_dm * m.omega
                    + side.sign * tb * (p.ed + p.grd * xi);
                assert_relative_eq!(g.ud, ud, max_relative = 1e-12, epsilon = 1e-18);
                assert_relative_eq!(g.rhod, rhod, max_relative = 1e-12, epsilon = 1e-18);
            }
        }
    }

    #[test]
    fn flank_force_is_the_scaled_curve_plus_damping_and_nothing_when_open() {
        // A linear curve k x: force k x, energy k x^2 / 2.
        let (k, w, c, x, xd) = (2e8, 0.25, 30.0, 4e-6, -1e-3);
        let curve = SpringCurve::linear(k);
        let f = flank_force(&curve, w, c, x, xd, true);
        assert!(f.closed);
        assert_relative_eq!(f.elastic, w * k * x, max_relative = 1e-12);
        assert_relative_eq!(f.total, w * k * x + c * xd, max_relative = 1e-12);
        assert_relative_eq!(f.energy, 0.5 * k * x * x, max_relative = 1e-12);
        assert_relative_eq!(f.dissipation, c * xd * xd, max_relative = 1e-12);
        // Without the energy: the same forces, no energy.
        let g = flank_force(&curve, w, c, x, xd, false);
        assert_eq!((g.elastic, g.total, g.energy), (f.elastic, f.total, 0.0));
        // An open or just touching flank carries nothing, whatever its rate.
        for x in [0.0, -1e-6] {
            assert_eq!(
                flank_force(&curve, w, c, x, xd, true),
                FlankForce::default()
            );
        }
    }

    #[test]
    fn station_forces_do_the_virtual_power_of_the_flank_forces() {
        let mut st = stage();
        st.runouts[SCREW] = RadialRunout {
            eccentricity: 4e-6,
            phase: 0.2,
        };
        st.lead_errors[NUT] = LeadError {
            deviation: -5e-5,
            amplitude: 2e-6,
            order: 1,
            phase: -1.0,
        };
        let curve = SpringCurve::linear(1e8);
        let (p, m) = (pose(), member());
        let xi = -1e-3;
        let flank = |elastic: f64, total: f64| FlankForce {
            closed: true,
            elastic,
            total,
            energy: 1e-3,
            dissipation: 0.5,
        };
        for index in [SCREW, NUT] {
            let side = ThreadSide::of(&st, index, &curve, &STATIONS);
            let g = station_geometry(&side, &m, &p, &RollerError::default(), xi);
            for flanks in [
                [flank(120.0, 125.0), flank(40.0, 38.0)],
                [flank(120.0, 125.0), FlankForce::default()],
            ] {
                let w = StationWeights {
                    wh: 0.4,
                    wh0: 0.5,
                    xi,
                    energy: true,
                    with_energy: true,
                };
                let (mut sums, mut q, mut load) = (
                    SideSums::default(),
                    RollerLoad::default(),
                    StageLoad::default(),
                );
                add_station(&side, &g, &flanks, &w, &mut sums, &mut q, &mut load);
                let (f1, f2) = (flanks[0].total, flanks[1].total);
                // Q . q' = -(f_1 - f_2) u' + (f_1 + f_2) rho' (Q = -dV/dq, x_1,2 = +-u - rho).
                let power = q.orbit * p.ald
                    + q.skew * p.gad
                    + q.spin * p.psd
                    + q.axial * p.zd
                    + q.float * p.ed
                    + q.tilt * p.grd
                    + load.member_rotation[index] * m.omega
                    + load.member_axial[index] * m.vz;
                let expected = -(f1 - f2) * g.ud + (f1 + f2) * g.rhod;
                assert_relative_eq!(power, expected, max_relative = 1e-10);
                assert_eq!(load.member_rotation[1 - index], 0.0);
                let (e1, e2) = (flanks[0].elastic, flanks[1].elastic);
                assert_eq!(sums.flank_normal, [e1, e2]);
                assert_eq!((sums.normal, sums.axial), (e1 + e2, e1 - e2));
                assert_eq!(sums.station_n, e1 * xi + e2 * xi);
                let closed = if flanks[1].closed { 2.0 } else { 1.0 };
                assert_eq!(load.dissipation, 0.5 * closed);
                assert_relative_eq!(load.potential, 0.4e-3 * closed, max_relative = 1e-12);
                assert_relative_eq!(sums.curve_energy, 0.5e-3 * closed, max_relative = 1e-12);
                let c = sums.centre(&side);
                assert_eq!(c.normal, (e1 + e2) / side.axial_to_normal);
                assert_eq!(c.weight, e1 / (e1 + e2));
                assert_relative_eq!(c.station, xi, max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn engagement_forces_do_minus_e_kappa_prime_times_the_phase_rate() {
        let st = stage();
        let curve = SpringCurve::linear(1e8);
        let (p, m) = (pose(), member());
        for index in [SCREW, NUT] {
            let side = ThreadSide::of(&st, index, &curve, &STATIONS);
            let (mut q, mut load) = (RollerLoad::default(), StageLoad::default());
            let g = 0.7;
            add_engagement(&side, g, &mut q, &mut load);
            // phase = z_m - z + L_m (home + alpha - th_m) / 2 pi (engagement_factor).
            let phase_rate = m.vz - p.zd + side.lead * (p.ald - m.omega) / TAU;
            let power = q.orbit * p.ald
                + q.axial * p.zd
                + load.member_rotation[index] * m.omega
                + load.member_axial[index] * m.vz;
            assert_relative_eq!(power, -g * phase_rate, max_relative = 1e-12);
        }
        // No discrete engagement: kappa = 1, kappa' = 0.
        let mut off = stage();
        off.engagement.on = false;
        let side = ThreadSide::of(&off, SCREW, &curve, &STATIONS);
        assert_eq!(engagement_factor(&side, &m, &p), (1.0, 0.0));
    }
}
