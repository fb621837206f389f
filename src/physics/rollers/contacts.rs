//! Every contact of the roller level, one function per kind, in the step order of the module
//! documentation: geometry (gaps and slips from the states), force law, generalized forces.
//! Each contact adds its force times the partial derivatives of its gap to the accumulators,
//! so the forces are exact gradients of the stored energy. The accumulation order is fixed
//! (threads, gears, journals per roller; washers per stage; the coupling last): floating-point
//! sums depend on it, and the restore and reference tests rely on bit-identical results.

use super::{
    body, roller, Acc, MemberState, RollerForces, RollerTrain, Stage, DRIVE_SLOT, NO_SLOT, TAU,
};
use crate::contact::{creep, norm2, penalty_energy, sliding, Laws};
use crate::drivetrain::{v, x, PHI};
use crate::threads::SpringCurve;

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
    /// Generalized force on the drive angle [N m].
    pub drive_q: f64,
    /// Dissipated power [W].
    pub dissipation: f64,
    /// Stored potential energy [J] (of the threads only when asked for).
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
            let frame = Frame {
                screw: self.member(&st.screw, y, omega),
                nut: self.member(&st.nut, y, omega),
                cage: std::array::from_fn(|k| y[c0 + k]),
            };
            let mut load = StageLoad::default();
            for j in 0..st.simulated {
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

    /// One thread side of one roller: at two stations xi_h carrying the shares w_h of the
    /// elastic model's load distribution, both flanks as compression-only contacts,
    ///   x1 = u - rho - c/2, x2 = -u - rho - c/2, V = w_h (E(x1) + E(x2)),
    /// u the axial approach of the thread phases (kinematics.rs) with a = alpha + gamma_t xi / R,
    /// rho = +-(e + gamma_r xi) tan(beta) the radial opening (outward opens the screw side,
    /// closes the nut side):
    ///   screw side: u_s = z_S - z + [L_s (a - th_S) - P_r (a - psi)] / 2pi,
    ///   nut side:   u_n = z - z_N + [P_r (a - psi) - L_n (a - th_N)] / 2pi;
    /// then the creep friction at the side's load centre. Returns the creep state's rates.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn thread_side(
        &self,
        i: usize,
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
        let (mut normal, mut axial, mut station_n) = (0.0, 0.0, 0.0);
        for &(wh, xi) in halves.iter() {
            if wh <= 0.0 {
                continue;
            }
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
            out.deflection += wh * u;
            let rho = rho_sign * (p.e + p.gr * xi) * tb;
            let rhod = rho_sign * (p.ed + p.grd * xi) * tb;
            let half_c = 0.5 * st.thread_clearance;
            let c_h = wh * st.thread_damping;
            let mut f_ax = 0.0;
            let mut f_rad = 0.0;
            for (sg, x, xd) in [
                (1.0, u - rho - half_c, ud - rhod),
                (-1.0, -u - rho - half_c, -ud - rhod),
            ] {
                if x > 0.0 {
                    let fe = wh * curve.force(x).0;
                    let f = fe + c_h * xd;
                    if energy {
                        load.potential += wh * curve.energy(x);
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
            let q_rot = -f_ax * dm;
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
        let (f1, f2, rates) =
            self.thread_friction(st, &m, p, screw, n_side, xs, creep_state, q, load);
        let (rs, rn) = (st.screw_radius, st.nut_radius);
        if screw {
            load.screw_rotation += f1 * rs;
            load.screw_axial += f2 * st.sin_beta;
            out.screw_contact = n_side;
            out.screw_axial = axial;
            out.screw_friction = norm2(f1, f2);
        } else {
            load.nut_rotation += f1 * rn;
            load.nut_axial += f2 * st.sin_beta;
            out.nut_contact = n_side;
            out.nut_axial = -axial;
            out.nut_friction = norm2(f1, f2);
        }
        rates
    }

    /// Creep friction of a thread side at its load centre xs: slip of the roller against the
    /// member at the pitch point, circumferential R a' -/+ r_r psi' - r_m th_m', along the
    /// flank sin(beta) (z' - z_m'); the creep law (contact.rs) relaxes over the rolling
    /// length. Returns the friction components and the creep state's rates.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn thread_friction(
        &self,
        st: &Stage,
        m: &MemberState,
        p: &Pose,
        screw: bool,
        n_side: f64,
        xs: f64,
        creep_state: [f64; 2],
        q: &mut RollerLoad,
        load: &mut StageLoad,
    ) -> (f64, f64, [f64; 2]) {
        let r_orb = st.orbit_radius();
        let (rm, spin_sign) = if screw {
            (st.screw_radius, -1.0)
        } else {
            (st.nut_radius, 1.0)
        };
        let rr = st.roller_radius;
        let sb = st.sin_beta;
        let v1 = r_orb * (p.ald + p.gad * xs / r_orb) + spin_sign * rr * p.psd - rm * m.omega;
        let v2 = sb * (p.zd - m.vz);
        let roll = 0.5 * ((rm * (m.omega - p.ald)).abs() + (rr * (p.psd - p.ald)).abs());
        let (f1, f2, zd1, zd2) = creep(
            &self.laws,
            n_side,
            creep_state[0],
            creep_state[1],
            v1,
            v2,
            roll,
        );
        load.dissipation += f1 * v1 + f2 * v2;
        q.orbit -= f1 * r_orb;
        q.skew -= f1 * xs;
        q.spin -= f1 * spin_sign * rr;
        q.axial -= f2 * sb;
        (f1, f2, [zd1, zd2])
    }
}

/// The synchronizing gears at both roller ends: delta = r_bG (th_G - a_k) + kappa r_br (psi -
/// a_k), kappa = +1 external (screw gear), -1 internal (ring gear); penetration g = |delta| -
/// b(e) with the half backlash changed by the centre distance (external: +dr sin(phi),
/// internal: -dr sin(phi), dr = e + gamma_r xi); force k(phase) g + c g' (seed 000's mesh,
/// gear.rs), plus seed 000's meshing impact, on each flank whose gap has closed.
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
    let phase = g.roller_teeth * (p.ps - p.al) / TAU + st.mesh_offset(j);
    let (k, dk) = g.stiffness.smooth(phase, g.transition);
    for (side, xi) in [(0usize, -g.station), (1, g.station)] {
        let a_k = p.al + p.ga * xi / r_orb;
        let ad_k = p.ald + p.gad * xi / r_orb;
        let d = rbg * (mate.theta - a_k) + kappa * rbr * (p.ps - a_k);
        let dd = rbg * (mate.omega - ad_k) + kappa * rbr * (p.psd - ad_k);
        let sb_g = kappa * g.sin_pressure_angle;
        let b = g.half_backlash + sb_g * (p.e + p.gr * xi);
        let bd = sb_g * (p.ed + p.grd * xi);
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
            let impact = if g.impact_peak > 0.0 {
                let rate = (g.roller_teeth * (p.psd - p.ald) / TAU).abs();
                let tau = (phase - phase.floor()) / rate.max(1e-300);
                crate::gear::impact_pulse(g.impact_peak, g.impact_duration, tau)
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
            q.orbit -= fg * sd * dd_da - e_phase;
            q.skew -= fg * sd * dd_da * xi / r_orb;
            q.spin -= fg * sd * kappa * rbr + e_phase;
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
