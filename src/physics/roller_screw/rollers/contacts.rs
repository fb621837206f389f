//! Every contact of the roller level, one function per kind, in the step order of the module
//! documentation: geometry (gaps and slips from the states), force law, generalized forces.
//! Each contact adds its force times the partial derivatives of its gap to the accumulators,
//! so the forces are exact gradients of the stored energy. The accumulation order is fixed
//! (threads, gears, journals per roller; washers per stage; the coupling last): floating-point
//! sums depend on it, and the restore and reference tests rely on bit-identical results.

use super::{
    body, roller, Acc, MemberState, RollerForces, RollerTrain, Stage, DRIVE_SLOT, NO_SLOT, TAU,
};
use super::{GearMesh, ThreadSideForces};
use crate::roller_screw::contact::{creep, norm2, penalty_energy, sliding, Laws};
use crate::roller_screw::drivetrain::{v, x, PHI};
use crate::roller_screw::flank::{SlipRow, SpinSlide};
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
    screw_rotation: f64,
    screw_axial: f64,
    nut_rotation: f64,
    nut_axial: f64,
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
        }
    }
}

/// What the rollers of a stage touch: screw, nut, the cage's state.
#[derive(Clone, Copy)]
struct Frame {
    screw: MemberState,
    nut: MemberState,
    cage: [f64; body::LEN],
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
            let mut load = StageLoad::default();
            for j in 0..st.simulated {
                if self.only.is_some_and(|only| only != (i, j)) {
                    continue;
                }
                let o = self.roller_offset(i, j);
                let p = Pose::read(y, o, st.home_angle(j));
                let mut q = RollerLoad::default();
                let mut out = RollerForces::default();
                for screw in [true, false] {
                    let k0 = o + if screw {
                        roller::SCREW_CREEP
                    } else {
                        roller::NUT_CREEP
                    };
                    let creep_rates = self.thread_side(
                        i,
                        j,
                        st,
                        &frame,
                        &p,
                        screw,
                        [y[k0], y[k0 + 1]],
                        energy,
                        &mut q,
                        &mut load,
                        &mut out,
                    );
                    if let Some(a) = acc.as_deref_mut() {
                        a.dy[k0] = creep_rates[0];
                        a.dy[k0 + 1] = creep_rates[1];
                    }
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
    /// u the axial approach of the thread phases (kinematics.rs) with a = alpha + gamma_t xi / R,
    /// rho = +-(e + gamma_r xi) tan(beta) the radial opening (outward opens the screw side,
    /// closes the nut side):
    ///   screw side: u_s = z_S - z + [L_s (a - th_S) - P_r (a - psi)] / 2pi,
    ///   nut side:   u_n = z - z_N + [P_r (a - psi) - L_n (a - th_N)] / 2pi;
    /// the discrete engagement scales V by kappa(phase) (engagement.rs); then the creep
    /// friction at the side's load centre. Returns the creep state's rates.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn thread_side(
        &self,
        i: usize,
        j: usize,
        st: &Stage,
        f: &Frame,
        p: &Pose,
        screw: bool,
        creep_state: [f64; 2],
        energy: bool,
        q: &mut RollerLoad,
        load: &mut StageLoad,
        out: &mut RollerForces,
    ) -> [f64; 2] {
        let (curve_s, curve_n) = self.curves[i];
        let (curve, halves): (&SpringCurve, _) = if screw {
            (curve_s, &self.halves[i].0)
        } else {
            (curve_n, &self.halves[i].1)
        };
        let m = if screw { f.screw } else { f.nut };
        let r_orb = st.orbit_radius();
        let (ls, ln, lr) = (st.screw_lead, st.nut_lead, st.roller_lead);
        let tb = st.tan_beta;
        // du/d(alpha), du/d(psi), du/d(theta_member), du/d(z), du/d(z_member)
        let (da, dp, dm, dz, dzm) = if screw {
            ((ls - lr) / TAU, lr / TAU, -ls / TAU, -1.0, 1.0)
        } else {
            ((lr - ln) / TAU, -lr / TAU, ln / TAU, 1.0, -1.0)
        };
        let rho_sign = if screw { 1.0 } else { -1.0 };
        // The roller's own errors (design.rs RollerError) and the member's radial run-out
        // (design.rs RadialRunout), physics.md, Manufacturing errors.
        let rerr = st.roller_errors.get(j).copied().unwrap_or_default();
        let runout = &st.runouts[usize::from(!screw)];
        // Discrete engagement (engagement.rs): the phase of the member's helix at the roller's
        // orbit angle in the roller's frame, phase = (z_m - z) + L_m (home + alpha - th_m) /
        // 2 pi, scales the side's stiffness by kappa(phase); V = kappa sum_h w_h E(x), so the
        // generalized forces take kappa times the curve's plus -E kappa' dphase/dq.
        let lm = if screw { ls } else { ln };
        let eng = &st.engagement;
        let (kappa, dkappa) = if eng.on {
            let phase = m.z - p.z + lm * (p.home + p.al - m.theta) / TAU;
            eng.mean_factor(phase, &st.phase_offsets[usize::from(!screw)])
        } else {
            (1.0, 0.0)
        };
        let mut curve_energy = 0.0;
        let (mut normal, mut axial, mut station_n) = (0.0, 0.0, 0.0);
        let mut flank_normal = [0.0f64; 2];
        for &(wh0, xi) in halves.iter() {
            if wh0 <= 0.0 {
                continue;
            }
            let wh = if eng.on { wh0 * kappa } else { wh0 };
            let a = p.al + p.ga * xi / r_orb;
            let ad = p.ald + p.gad * xi / r_orb;
            let (u, ud) = if screw {
                (
                    m.z - p.z + (ls * (a - m.theta) - lr * (a - p.ps)) / TAU,
                    m.vz - p.zd + (ls * (ad - m.omega) - lr * (ad - p.psd)) / TAU,
                )
            } else {
                (
                    p.z - m.z + (lr * (a - p.ps) - ln * (a - m.theta)) / TAU,
                    p.zd - m.vz + (lr * (ad - p.psd) - ln * (ad - m.omega)) / TAU,
                )
            };
            // Lead errors of the member's thread (design.rs LeadError): the flank lies off by
            // e(chi, zeta) at the contact's material angle chi = a - th_m and axial position
            // zeta = z + xi - z_m; the screw's enters u_s as +e, the nut's u_n as -e.
            let err = &st.lead_errors[usize::from(!screw)];
            let (u, ud, da, dm, dz, dzm) = if err.is_zero() {
                (u, ud, da, dm, dz, dzm)
            } else {
                let sigma = if screw { 1.0 } else { -1.0 };
                let (e, e_chi, e_zeta) = err.at(p.home + a - m.theta, p.z + xi - m.z);
                (
                    u + sigma * e,
                    ud + sigma * (e_chi * (ad - m.omega) + e_zeta * (p.zd - m.vz)),
                    da + sigma * e_chi,
                    dm - sigma * e_chi,
                    dz + sigma * e_zeta,
                    dzm - sigma * e_zeta,
                )
            };
            // Pitch deviation of the roller: its flank at station xi lies axially off by
            // eps xi, which enters u_s as -eps xi and u_n as +eps xi (like the roller's z).
            let u = u - rho_sign * rerr.pitch_deviation * xi;
            out.deflection += wh0 * u;
            let rho = rho_sign * (p.e + p.gr * xi) * tb;
            let rhod = rho_sign * (p.ed + p.grd * xi) * tb;
            // Radial interference of the flanks: the roller's pitch radius deviation d_d / 2 and
            // the member surface's run-out towards the roller, +delta_r for the screw, -delta_r
            // for the nut, at the contact's material angle chi = home + a - th_m; each closes
            // both flanks by its radial amount times tan(beta), as the float e does.
            let (rho, rhod, drho_da, drho_dm) = if runout.is_zero() {
                let c = tb * 0.5 * rerr.pitch_diameter_deviation;
                (rho - c, rhod, 0.0, 0.0)
            } else {
                let (dr, dr_chi) = runout.at(p.home + a - m.theta);
                let c = tb * (0.5 * rerr.pitch_diameter_deviation + rho_sign * dr);
                // d rho / d chi; chi grows with a and falls with th_m.
                let k = -tb * rho_sign * dr_chi;
                (rho - c, rhod + k * (ad - m.omega), k, -k)
            };
            let half_c = 0.5 * st.thread_clearance;
            let c_h = wh * st.thread_damping;
            let mut f_ax = 0.0;
            let mut f_rad = 0.0;
            for (fl, sg, x, xd) in [
                (0usize, 1.0, u - rho - half_c, ud - rhod),
                (1, -1.0, -u - rho - half_c, -ud - rhod),
            ] {
                if x > 0.0 {
                    // The curve's energy only where it enters (the engagement's kappa') or is
                    // asked for, from the force's segment lookup.
                    let with_energy = energy || dkappa != 0.0;
                    let (fx, e) = if with_energy {
                        curve.force_energy(x)
                    } else {
                        (curve.force(x).0, 0.0)
                    };
                    let fe = wh * fx;
                    flank_normal[fl] += fe;
                    let f = fe + c_h * xd;
                    if with_energy {
                        if energy {
                            load.potential += wh * e;
                        }
                        curve_energy += wh0 * e;
                    }
                    load.dissipation += c_h * xd * xd;
                    f_ax += sg * f;
                    f_rad += f;
                    normal += fe;
                    axial += sg * fe;
                    station_n += fe * xi;
                }
            }
            // Q = -f_ax du/dq + f_rad drho/dq
            q.orbit -= f_ax * da;
            q.skew -= f_ax * da * xi / r_orb;
            q.spin -= f_ax * dp;
            q.axial -= f_ax * dz;
            let q_rot = -f_ax * dm + f_rad * drho_dm;
            let q_ax = -f_ax * dzm;
            if screw {
                load.screw_rotation += q_rot;
                load.screw_axial += q_ax;
            } else {
                load.nut_rotation += q_rot;
                load.nut_axial += q_ax;
            }
            q.float += f_rad * rho_sign * tb;
            q.tilt += f_rad * rho_sign * tb * xi;
            if drho_da != 0.0 {
                q.orbit += f_rad * drho_da;
                q.skew += f_rad * drho_da * xi / r_orb;
            }
        }
        if dkappa != 0.0 {
            // -E kappa' dphase/dq: dphase/d(alpha) = L_m / 2 pi, d/d(th_m) = -L_m / 2 pi,
            // d/dz = -1, d/dz_m = +1.
            let g = curve_energy * dkappa;
            q.orbit -= g * lm / TAU;
            q.axial += g;
            if screw {
                load.screw_rotation += g * lm / TAU;
                load.screw_axial -= g;
            } else {
                load.nut_rotation += g * lm / TAU;
                load.nut_axial -= g;
            }
        }
        let to_normal = if screw {
            st.screw_axial_to_normal
        } else {
            st.nut_axial_to_normal
        };
        let n_side = normal / to_normal;
        let xs = if normal > 0.0 {
            station_n / normal
        } else {
            0.0
        };
        let weight = if normal > 0.0 {
            flank_normal[0] / normal
        } else {
            1.0
        };
        let fr = self.thread_friction(st, &m, p, screw, n_side, weight, xs, creep_state, q, load);
        let side = ThreadSideForces {
            normal: n_side,
            flanks: [flank_normal[0] / to_normal, flank_normal[1] / to_normal],
            friction: fr.components,
            spin_moment: fr.spin_moment,
            slip: fr.slip,
        };
        if screw {
            out.screw_contact = n_side;
            out.screw_axial = axial;
            out.screw_friction = norm2(fr.f1, fr.f2);
            out.screw = side;
        } else {
            out.nut_contact = n_side;
            out.nut_axial = -axial;
            out.nut_friction = norm2(fr.f1, fr.f2);
            out.nut = side;
        }
        fr.rates
    }

    /// Friction of a thread side at its load centre xs (flank.rs): the sliding velocity of
    /// the roller against the member at the flanks' contact point, in the tangent plane
    /// (t1 circumferential, t2 up the flank; the two flanks' geometry blended by their loads,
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
        st: &Stage,
        m: &MemberState,
        p: &Pose,
        screw: bool,
        n_side: f64,
        weight: f64,
        xs: f64,
        creep_state: [f64; 2],
        q: &mut RollerLoad,
        load: &mut StageLoad,
    ) -> SideFriction {
        let side = usize::from(!screw);
        let k = &st.flanks[side];
        let r_orb = st.orbit_radius();
        let rm = if screw {
            st.screw_radius
        } else {
            st.nut_radius
        };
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
        let (c1, c2, zd1, zd2) = creep(
            &self.laws,
            n_side,
            creep_state[0],
            creep_state[1],
            v1,
            v2,
            roll,
        );
        // Slide and spin share the patch: one contact's radius at the mean load per thread.
        let spin = n_z * (p.psd - m.omega);
        let a = st.spin_radius[side] * n_side.max(0.0).cbrt();
        let vs = self.laws.friction.static_velocity;
        let kappa = spin.abs() * a / (norm2(v1, v2) + vs);
        let (phi_f, phi_m) = SpinSlide::get().at(kappa);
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
        if screw {
            load.screw_rotation += member_rotation;
            load.screw_axial += member_axial;
        } else {
            load.nut_rotation += member_rotation;
            load.nut_axial += member_axial;
        }
        let on_roller = |c: fn(&SlipRow) -> f64| -(f1 * c(&rows[0]) + f2 * c(&rows[1]));
        SideFriction {
            f1,
            f2,
            components: [
                on_roller(|r| r.float),
                on_roller(|r| r.orbit) / r_orb,
                on_roller(|r| r.axial),
            ],
            spin_moment: moment,
            slip: norm2(v1, v2),
            rates: [zd1, zd2],
        }
    }
}

/// What a thread side's friction returns: the creep forces along t1, t2 \[N\], the friction
/// force on the roller in (radial, tangential, axial) \[N\], the spin moment \[N m\], the sliding
/// speed \[m/s\], the creep state's rates.
struct SideFriction {
    f1: f64,
    f2: f64,
    components: [f64; 3],
    spin_moment: f64,
    slip: f64,
    rates: [f64; 2],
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
            let damp = g.damping * pend;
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
                load.nut_rotation -= fg * sd * rbg;
            } else {
                load.screw_rotation -= fg * sd * rbg;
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
                load.nut_axial += fw * sgn / w;
            } else {
                load.screw_axial += fw * sgn / w;
            }
            let vs = st.washer_radius * (om_c - carrier.omega);
            let (f1, _) = sliding(&laws.friction, fw, vs, 0.0);
            load.dissipation += f1 * vs / w;
            load.cage_rotation -= f1 * st.washer_radius / w;
            if st.carrier_is_nut {
                load.nut_rotation += f1 * st.washer_radius / w;
            } else {
                load.screw_rotation += f1 * st.washer_radius / w;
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
        (f.screw, load.screw_rotation, load.screw_axial),
        (f.nut, load.nut_rotation, load.nut_axial),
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
