//! Closed-form efficiency of a stage from the flank contact kinematics and the friction law
//! (fmu-pack/doc/physics.md, Efficiency): the rigid speeds make the sliding velocity v_t and
//! the spin w_n at each side's contact point ([`crate::roller_screw::flank`]); with the load F shared by
//! the n rollers, each side's normal force is N = F / (n c) (c = cos(beta) cos(lambda), the
//! axial share of the normal), and sliding with spin over the Hertz patch dissipates
//! mu N (|v_t| phi_F(kappa) + a |w_n| phi_M(kappa)) per roller and side (Johnson's slide and
//! spin, kappa = |w_n| a / (|v_t| + v_s)). The efficiency is then
//!   forward:      eta = F v / (F v + P_loss)
//!   back-driven:  eta' = (F v - P_loss) / (F v)   (negative: self-locking)
//! with v the rigid speed of the translating member. It neglects what the friction does to
//! the normal forces (second order in mu), the creep law's rolling reduction of the sliding
//! traction, and the gears, journals and washers: the roller-level model includes all of
//! them, and the tests compare the two.

use crate::roller_screw::flank::SpinSlide;
use crate::roller_screw::kinematics;
use crate::roller_screw::rollers::{Axial, Rotation, Stage};
use std::f64::consts::TAU;

/// Loss of one thread side at the rigid speeds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideLoss {
    /// Sliding speed at the contact point, in the tangent plane \[m/s\].
    pub slip: f64,
    /// Spin about the contact normal \[rad/s\].
    pub spin: f64,
    /// Spin ratio kappa \[-\].
    pub kappa: f64,
    /// Normal force of one roller's side \[N\].
    pub normal: f64,
    /// Dissipated power of the side, all rollers \[W\].
    pub power: f64,
}

/// The closed-form estimate of one stage at a drive speed and load.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageEfficiency {
    /// Speed of the translating member against the other \[m/s\].
    pub speed: f64,
    /// Screw side, nut side.
    pub sides: [SideLoss; 2],
    /// Forward efficiency F v / (F v + P_loss) \[-\].
    pub forward: f64,
    /// Back-driven efficiency (F v - P_loss) / (F v) \[-\]; at most zero means self-locking.
    pub backward: f64,
}

/// Rigid speeds of a stage whose driven member turns at `drive_speed` (the other member does
/// not turn): orbit, absolute roller spin, and the axial speeds of roller, screw and nut
/// from the persistent contact of both sides (the thread approaches of kinematics.rs held
/// constant), the non-translating member at rest.
pub fn rigid_speeds(st: &Stage, drive_speed: f64) -> [f64; 6] {
    let (ds, dr) = (2.0 * st.screw_radius, 2.0 * st.roller_radius);
    let screw_turns = st.screw.rotation != Rotation::Fixed;
    let (ws, wn, orbit, spin) = if screw_turns {
        let k = kinematics::standard_roller_speeds(drive_speed, ds, dr);
        (drive_speed, 0.0, k.orbit, k.orbit - k.spin)
    } else {
        let k = kinematics::inverted_roller_speeds(drive_speed, ds, dr);
        (0.0, drive_speed, k.orbit, k.orbit + k.spin)
    };
    let (ls, ln, lr) = (st.screw_lead, st.nut_lead, st.roller_lead);
    // u_s' = z_S' - z' + [L_s (a' - w_S) - P (a' - psi')] / 2 pi = 0,
    // u_n' = z' - z_N' + [P (a' - psi') - L_n (a' - w_N)] / 2 pi = 0.
    let bs = (ls * (orbit - ws) - lr * (orbit - spin)) / TAU;
    let bn = (lr * (orbit - spin) - ln * (orbit - wn)) / TAU;
    let screw_moves = st.screw.axial != Axial::Fixed;
    let (z, zs, zn) = if screw_moves {
        // Nut at rest: z' = -bn, z_S' = z' - bs.
        let z = -bn;
        (z, z - bs, 0.0)
    } else {
        // Screw at rest: z' = bs, z_N' = z' + bn.
        let z = bs;
        (z, 0.0, z + bn)
    };
    [orbit, spin, z, ws, wn, if screw_moves { zs } else { zn }]
}

/// The closed-form efficiency of a stage at drive speed `drive_speed` \[rad/s\] and axial load
/// `force` \[N\] (magnitude) for the friction coefficient `mu` (the sliding value) and the
/// creep law's static slip speed `v_s` \[m/s\].
///
/// Normal forces from the statics of one roller in its axial section (fmu-pack/doc/physics.md,
/// Efficiency): the loaded flanks of the two sides are parallel, so the sliding side's
/// friction f, which lies in its flank, can be taken up only by the back flank of the rolling
/// side, N_b = f / sin(2 beta); the member's axial balance then gives the rolling side's
/// loaded flank N_0 + N_b and the sliding side's N_sl = N_0 + f tan(beta), f = mu phi_F N_sl,
/// so N_sl = N_0 / (1 - mu phi_F tan(beta)) driving forward. Back-driven the friction
/// reverses and the sliding side's own back flank takes it: loaded flank N_0 + f cot(2 beta),
/// back flank f / sin(2 beta), both sliding, N_sl = N_0 / (1 - mu phi_F cot(beta)) in all,
/// and the rolling side carries N_0 alone.
pub fn stage_efficiency(
    st: &Stage,
    drive_speed: f64,
    force: f64,
    mu: f64,
    v_s: f64,
) -> StageEfficiency {
    let forward = stage_losses(st, drive_speed, force, mu, v_s, 1.0);
    let backward = stage_losses(st, drive_speed, force, mu, v_s, -1.0);
    let out = force * forward.0;
    let loss = |s: &[SideLoss; 2]| s[0].power + s[1].power;
    StageEfficiency {
        speed: forward.0,
        sides: forward.1,
        forward: out / (out + loss(&forward.1)),
        backward: (out - loss(&backward.1)) / out,
    }
}

/// Speed of the translating member and the side losses, driving forward (`sense` +1) or
/// back-driven (-1).
fn stage_losses(
    st: &Stage,
    drive_speed: f64,
    force: f64,
    mu: f64,
    v_s: f64,
    sense: f64,
) -> (f64, [SideLoss; 2]) {
    let speeds = rigid_speeds(st, drive_speed);
    let v_member = speeds[5];
    let n = st.rollers as f64;
    let tb = st.tan_beta;
    let sin2b = 2.0 * tb / (1.0 + tb * tb);
    let kin = side_kinematics(st, &speeds);
    // The sliding side: the one with the larger slip.
    let sliding = usize::from(kin[1].slip > kin[0].slip);
    let n0 = |side: usize| force / (n * kin[side].to_normal);
    let lever = if sense > 0.0 { tb } else { 1.0 / tb };
    let n_sl = sliding_normal(st, &kin[sliding], sliding, n0(sliding), mu, v_s, lever);
    let (_, _, pf, _) = patch(st, &kin[sliding], sliding, n_sl, v_s);
    let f = mu * pf * n_sl;
    let n_back = f / sin2b;
    let rolling = 1 - sliding;
    // Forward: the rolling side's back flank takes f; back-driven, the sliding side's own
    // back flank (loaded flank N_0 + f cot(2 beta), back flank f / sin(2 beta)).
    let cot2b = (1.0 - tb * tb) / (2.0 * tb);
    let flanks = |side: usize| -> [f64; 2] {
        match (side == sliding, sense > 0.0) {
            (true, true) => [n_sl, 0.0],
            (true, false) => [n0(sliding) + f * cot2b, n_back],
            (false, true) => [n0(rolling) + n_back, n_back],
            (false, false) => [n0(rolling), 0.0],
        }
    };
    let mut sides = [SideLoss::default(); 2];
    for side in [sliding, rolling] {
        sides[side] = side_loss(st, &kin[side], side, flanks(side), n * mu, v_s);
    }
    (v_member.abs(), sides)
}

/// Sliding speed, spin about the normal and axial-to-normal factor cos(beta) cos(lambda) of
/// one thread side at the rigid speeds (flank +1's contact point, flank.rs).
#[derive(Clone, Copy)]
struct SideKinematics {
    slip: f64,
    spin: f64,
    to_normal: f64,
}

/// The screw side's and the nut side's kinematics at the rigid speeds ([`rigid_speeds`]).
fn side_kinematics(st: &Stage, speeds: &[f64; 6]) -> [SideKinematics; 2] {
    let [orbit, spin, z, ws, wn, v_member] = *speeds;
    let screw_moves = st.screw.axial != Axial::Fixed;
    std::array::from_fn(|side| {
        let screw = side == 0;
        let fk = &st.flanks[side][0];
        let (w_m, z_m) = match (screw, screw_moves) {
            (true, true) => (ws, v_member),
            (true, false) => (ws, 0.0),
            (false, true) => (wn, 0.0),
            (false, false) => (wn, v_member),
        };
        let slip = |k: usize| {
            let r = &fk.rows[k];
            r.orbit * orbit
                + r.spin * spin
                + r.axial * z
                + r.member_rotation * w_m
                + r.member_axial * z_m
        };
        let c = if screw {
            st.screw_axial_to_normal
        } else {
            st.nut_axial_to_normal
        };
        SideKinematics {
            slip: slip(0).hypot(slip(1)),
            spin: fk.normal_axial * (spin - w_m),
            to_normal: c,
        }
    })
}

/// Johnson's slide and spin over the patch of one contact of side `side` at normal force
/// `normal`: the contact radius a, the spin ratio kappa = |w_n| a / (|v_t| + v_s) and the
/// factors phi_F, phi_M (flank.rs SpinSlide).
fn patch(
    st: &Stage,
    k: &SideKinematics,
    side: usize,
    normal: f64,
    v_s: f64,
) -> (f64, f64, f64, f64) {
    let a = st.spin_radius[side] * normal.max(0.0).cbrt();
    let kappa = k.spin.abs() * a / (k.slip + v_s);
    let (pf, pm) = SpinSlide::get().at(kappa);
    (a, kappa, pf, pm)
}

/// The sliding side's normal force N_sl = N_0 / (1 - mu phi_F lever) (lever tan(beta)
/// forward, cot(beta) back-driven, [`stage_efficiency`]): its friction f = mu phi_F N_sl acts
/// over its whole normal force, a fixed point for phi_F at that load (a few passes converge).
fn sliding_normal(
    st: &Stage,
    k: &SideKinematics,
    side: usize,
    n0: f64,
    mu: f64,
    v_s: f64,
    lever: f64,
) -> f64 {
    let mut n_sl = n0;
    for _ in 0..50 {
        let (_, _, pf, _) = patch(st, k, side, n_sl, v_s);
        // (At mu phi_F tan(beta) >= 1 the friction would wedge the roller: it jams.)
        let next = n0 / (1.0 - mu * pf * lever).max(1e-3);
        let done = (next - n_sl).abs() <= 1e-13 * next;
        n_sl = next;
        if done {
            break;
        }
    }
    n_sl
}

/// The loss of one side whose flank +1 and flank -1 carry the normal forces `normals`: each
/// loaded flank dissipates mu N (|v_t| phi_F + a |w_n| phi_M) per roller (`n_mu` = rollers
/// times mu).
fn side_loss(
    st: &Stage,
    k: &SideKinematics,
    side: usize,
    normals: [f64; 2],
    n_mu: f64,
    v_s: f64,
) -> SideLoss {
    let mut power = 0.0;
    let mut kappa0 = 0.0;
    for (f, &nf) in normals.iter().enumerate() {
        if nf <= 0.0 {
            continue;
        }
        let (a, kappa, pf, pm) = patch(st, k, side, nf, v_s);
        if f == 0 {
            kappa0 = kappa;
        }
        power += n_mu * nf * (k.slip * pf + a * k.spin.abs() * pm);
    }
    SideLoss {
        slip: k.slip,
        spin: k.spin,
        kappa: kappa0,
        normal: normals[0],
        power,
    }
}
