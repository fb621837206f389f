//! documentation/index.html of each FMU, generated from the same variable tables as the
//! modelDescription.xml, plus the model's equations with their sources.

use rollerscrew::generated::{
    inverted_roller_screw as inv, roller_screw as std_, two_stage_roller_screw as two, GROUP_DOCS,
};
use rollerscrew::variables::{display_factor, Causality, DefaultExperiment, VarInfo, VarType};
use std::fmt::Write;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn shown(info: &VarInfo, si: &str) -> String {
    if info.ty != VarType::Real || info.display_unit.is_empty() {
        return si.to_string();
    }
    match (
        si.parse::<f64>(),
        display_factor(info.unit, info.display_unit),
    ) {
        (Ok(x), Some(f)) => format!("{si} ({} {})", fmt_sig(x * f), info.display_unit),
        _ => si.to_string(),
    }
}

fn fmt_sig(x: f64) -> String {
    let s = format!("{:.6}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

const COMMON_EQUATIONS: &str = r#"
<h2>Model</h2>
<p>Step order, once per communication step: hold the inputs; build the drive train from the
parameters (kinematics give each stage's lead, the elastic thread model its force-deflection curve, the
ramp its factor); integrate from <i>t</i> to exactly <i>t</i> + <i>h</i>, by default with the
adaptive, error-controlled Dormand-Prince 5(4) (<code>solver.relativeTolerance</code>, steps up to
<code>solver.maxStep</code>), or with the real-time profile (<code>solver.method</code> = 1): classical
Runge-Kutta 4 in equal substeps no longer than <code>solver.fixedStep</code>, a fixed cost per step,
or (<code>solver.method</code> = 2) the implicit, L-stable TR-BDF2 of Hosea and Shampine for stiff
settings;
compute the outputs.</p>
<p>Lumped model (dynamics.model = 0). Stage <i>i</i> of lead <i>L<sub>i</sub></i> moves member <i>i</i> (member 0 is the frame):</p>
<pre>
u_i  = x_(i-1) + L_i phi / (2 pi) - x_i              compliance deflection
F_i  = f_i(u_i) + c_i du_i/dt                        thread axial force (threadAxialForce)
m_i x_i'' = F_i - F_(i+1),  m_S x_S'' = F_S + r(t) F_ext
T    = sum_i L_i F_i / (2 pi)                        drive torque, ideal threads
speed-driven:   phi' = r(t) omega_cmd
torque-driven:  J omega' = r(t) T_cmd - T
r(t) = s^2 (3 - 2 s), s = (t - t0) / ramp.duration  (cubic STEP, physics.md)
</pre>
<p>Start: drive angle zero, every stage in static equilibrium under the ramped load.
Transmission error = load.position - rigidPosition, rigidPosition = sum_i L_i phi / (2 pi)
(seed 001: simulated minus theoretical position). Energy account: driveWork + loadWork =
dissipated + stored - stored(t0) holds to the integrator's accuracy.</p>
<h3>Elastic threads (f_i)</h3>
<p>Each stage's force-deflection curve f_i(u) comes from its threads, solved at
initialization at 33 loads from zero to <code>maxLoad</code> and interpolated by cubic
Hermite through the values and tangent stiffnesses (its energy integral is exact; both
flanks follow the same law, so a reversed load mirrors the curve):</p>
<ul>
<li>Tooth deformation of screw, roller and nut teeth (physics.md after Yamamoto): bending,
shear, root tilt, root shear, and the radial dilation of the nut (outer diameter
<code>nutOuterDiameter</code>), of the solid or hollow screw (<code>screwBore</code>) and the solid
roller. The tooth is loaded at the pitch line (thickness P/2) with dedendum
<code>dedendumRatio</code> P: a = P/2 + 2 h_f tan(beta), b = P/2, c = h_f. Load convention: W is
the load per unit circumferential length of a thread turn carrying c point contacts of load Q,
W = c Q / (pi D) (c = roller count for screw and nut, 1 for a roller): Yamamoto's smeared ring.
It is stiffer than a tooth under a point load, so tooth deflection and root stress are lower
bounds. Seed 000's printed bending term differs from Yamamoto's by a factor of about four at
physics.md's check point (its ln(b/a) for ln(a/b), (1 - mu)^2 for 1 - nu^2, and a term not
homogeneous in c); we take it as a typo and use Yamamoto's.</li>
<li>Hertz point contact on both flanks (physics.md after Harris): roller flank arc of radius
r_r / sin(beta), straight screw and nut flanks; curvature sums sin(beta)(2/r_r + 1/r_s) and
sin(beta)(2/r_r - 1/r_n); ellipticity from the exact complete elliptic integrals (AGM);
approach, semi-axes, peak pressure 3Q/(2 pi a b). An axial load Q_a is the normal load
Q_a / (cos(beta) cos(lambda)).</li>
<li>Load distribution over the engaged threads of one roller (seed 000's compatibility
loops, written as the equivalent bar-and-contact network): nodes at every thread for the
screw, the roller and the nut; bars of one pitch between them (E A / P, screw and nut areas
shared among the rollers); at each thread a screw-side and a nut-side contact of axial law
w = tooth Q + hertz Q^(2/3), compression only (a contact opens rather than pull); the nut is
supported at its first thread, the screw loaded at the same end (<code>sameSideLoading</code>,
the uneven case) or the other. Solved by Newton with backtracking; optional thread relief
(<code>threadRelief</code> over <code>threadReliefThreads</code>), nut lead error
(<code>pitchError</code>) and per-thread modifications or measured deviations
(<code>nutThreadModification[i]</code>, <code>screwThreadModification[i]</code>) enter as initial
clearances; only their differences matter (the tightest contact of each side is the reference). All rollers share the load equally.</li>
<li>Outputs at the current load: tangent <code>axialStiffness</code>, the load share of each
thread on each side (<code>nutThreadShare[i]</code>, <code>screwThreadShare[i]</code>, from the
nut's supported end), the largest Hertz peak pressure, the largest tooth-root bending stress
6 W c / a^2.</li>
</ul>
<h3>Roller-level dynamics (dynamics.model = 1, the default, or 2)</h3>
<p>Instead of one spring per stage, every roller (2) or one representative roller standing for
all (1; exact when the rollers are identical and the mating gear's teeth are a multiple of the
roller count, as in every default design) has its own states, and the rollers touch screw, nut and
cage only through contact forces, as in seeds 001/002's multibody model. Per roller: orbit angle
alpha, absolute spin psi, axial position z, radial float e, tilt gamma_r in the radial-axial
plane, skew gamma_t about the radial axis, with their rates, and two creep states of each thread
side. Per stage: the cage (angle, axial position). Members: the drive angle, the translating
member(s). Step order of one evaluation (src/model/rollers.rs): geometry, then force laws,
then Newton-Euler:</p>
<ul>
<li>Threads. The axial approach of a side follows from the thread phases, with hands (standard:
all threads left-hand; inverted: screw and nut left-hand, rollers right-hand, the only hands that
keep the rolling side locked): u_s = z_S - z + [L_s (a - th_S) - P_r (a - psi)] / 2 pi,
u_n = z - z_N + [P_r (a - psi) - L_n (a - th_N)] / 2 pi, a = alpha + gamma_t xi / R. Each side
acts at two stations xi carrying the two halves of issue 3's load distribution (shares and load
centres at the held load), both flanks as compression-only contacts x = +-u - rho - c/2 with
rho = +-(e + gamma_r xi) tan(beta) the radial opening and c the thread play
(<code>threadClearance</code>). Force law: issue 3's curve per roller and side (the stage curve with its
deflection split between the sides in the ratio of their tooth and Hertz approaches, so that in
series they give the stage curve back exactly), plus damping 2 <code>axialDamping</code> / n per side
(the lumped model's damping at low frequency).</li>
<li>Friction on the threads from the slip at the pitch points (circumferential R a' -/+ r_r psi'
- r_m th_m', along the flank sin(beta) (z' - z_m')), by a LuGre-form creep law whose sliding limit
is seed 001's mu(|v|) (static 0.15 up to 1 mm/s, STEP to dynamic 0.10 at 1.5 mm/s, Table 2):
s' = v - [|v| / (mu(|v|) s0) + V_roll / L] s, F = (N/s0)(s + tau s'). At rest it is a spring
N/s0 (<code>creepLength</code> s0), in steady sliding F = mu N |v| / (|v| + mu s0 V_roll / L) (2.7 % below
mu N on the inverted nut side at 1200 rpm), and while rolling it relaxes over the
rolling length L (<code>rollingLength</code>, about the contact width), so rolling traction follows
the creepage slip / rolling speed (Kalker) instead of sticking for ever. In the inverted PRSM the
screw side rolls and the nut side slides axially at the screw speed: that sliding is where the
efficiency goes.</li>
<li>Synchronizing gears at both roller ends: mesh displacement on the line of action
delta = r_bG (th_G - a_k) +- r_br (psi - a_k) (external screw gear +, internal ring gear -),
backlash <code>gearBacklash</code> changed by the centre distance (e + gamma_r xi) sin(phi), single/double
tooth-pair stiffness from the contact ratio (a square wave with C1 transitions of
<code>dynamics.meshTransition</code> mesh periods; c' = <code>gearToothStiffness</code> per face width), damping
while in contact, and seed 000's meshing-impact half sine at each engagement
(<code>gearImpactVelocity</code>, off by default: the seed gives no value).</li>
<li>Journals in the cage holes at both ends: offset of journal from hole (radial
e + gamma_r xi, tangential R (alpha - th_C) + gamma_t xi) against the radial clearance
<code>journalClearance</code>, by seed 001's penalty law f = k d^m1 + c d' |d'|^m2 d^m3 (Table 2,
k = 1e5 N/mm^2 with m1 = 2), with seed 001's friction law on the journal's spin and axial slip.
Cage faces against the washers on the member the rollers travel with (<code>washerClearance</code>),
same laws.</li>
<li>Dynamics: every contact force times the partial derivatives of its gap or slip is its
generalized force, so the forces are exact gradients of the stored energy and the energy
account closes (the mesh stiffness is smooth for that reason). Orbit and radial float with the
centrifugal and Coriolis terms; gyroscopic moments of the tilting, spinning roller neglected.
A representative roller's reactions count rollerCount times.</li>
<li>Start: drive angle zero, members, rollers and cages at the static state under the held
(ramped) load with the kinematic speeds. Outputs: screwContactForce, nutContactForce (mean
normal thread force per roller, seed 001's F_rs and F_rn), gearForceLeft/Right (signed by the
flank), journalForceLeft/Right, cageSpeed, the roller speeds from the states, per roller
roller[k].screwContactForce, .nutContactForce, .orbitSpeed, .spinSpeed; energy.efficiency over
the window after the ramp.</li>
</ul>
<p>The lumped model above remains as dynamics.model = 0: the real-time profile for hardware in the
loop (with solver.method = 1) and the reference the roller level must reach at low frequency
(tests: the static deflection of both models is the same to 1e-6).</p>
<h3>Strength and buckling (seed 003)</h3>
<p>Core stress of each screw as seed 003 writes it, 4F / (pi d_0^2), and for the hollow
secondary screw 4F / (pi (d_02^2 - d_01^2)) (its bore is the primary screw's pitch diameter);
the von Mises stress at the root diameter with the stage's torque, sqrt(sigma^2 + 3 tau^2)
(physics.md), and the safety factor against <code>material.yieldStrength</code>. Column: slenderness
lambda = mu_1 mu_2 L / i with i of the thinnest section at its root diameter; critical stress
sigma_l (lambda &lt; lambda_l = (a - sigma_l)/b), a - b lambda (up to lambda_p), pi^2 E / lambda^2
beyond; critical load sigma_c A. The two-stage actuator is a stepped fixed-free column (primary
screw at the base, secondary hollow screw towards the push rod): its Euler load from
cos(k1 l1) cos(k2 l2) = (k1/k2) sin(k1 l1) sin(k2 l2) (Timoshenko and Gere 2.9), and mu_2 from
seed 003's F_c = pi^2 E I_1 / (mu_1 mu_2 L)^2. A warning is logged once each time a safety
factor falls below <code>strength.requiredSafetyFactor</code> or a load passes <code>maxLoad</code>.</p>
<h3>Sign conventions</h3>
<p>Positive drive angle and speed advance the translating member in +x. load.force is the
external force on the translating member, positive in +x: a load resisting forward travel is
negative (the default experiments apply a resisting load). drive.torque is the torque the
mechanism takes at the drive, positive when the motor supplies power.</p>
<h3>Roller count</h3>
<p>The papers do not state it. The default is the largest count n that (a) fits: neighbouring
roller gear tip circles (diameter d_r + 2m) do not overlap on the orbit of diameter d_s + d_r,
i.e. (d_s + d_r) sin(pi/n) &gt; d_r + 2m; and (b) lets identical rollers be equally spaced on
the gear they mesh with: its tooth count is divisible by n.</p>
"#;

fn mechanism_text(id: &str) -> &'static str {
    match id {
        "RollerScrew" => {
            r#"
<h2>Mechanism: standard planetary roller screw (seed 000)</h2>
<p>The screw is driven, the nut translates with the rollers, ring gears in the nut mesh with the
roller gears, a carrier holds the rollers. Kinematics (seed 003, single stage; physics.md):
carrier omega_c = omega_s d_s / (2 (d_s + d_r)); roller spin relative to the carrier
omega_R = (d_s + 2 d_r) / d_r omega_c; nut speed v = omega_s n_s P / (2 pi).</p>
<p>Design: seed 000's table made consistent. As printed (d_s/d_r/d_n = 25/10/45 mm, starts
5/1/5) the nut and roller helix angles differ (5.05 deg against 4.55 deg; equal helices need
n_n = d_n/d_r = 4.5 starts), so the rollers could not stay locked to the nut: they would slip or
migrate axially, and the roller-level model jams on it (the thread phases of the nut side drift
at a fixed rate, src/model/kinematics.rs). We keep the nut (45 mm, 5 starts, ring gears of 90
teeth), the pitch 2.5 mm, the flank angle 45 deg and the module 0.5 mm, and take
d_r = d_n / n_n = 9 mm (roller gears 18 teeth) and d_s = d_n - 2 d_r = 27 mm: 10 rollers by the
rule below (11 would fit but cannot be equally spaced on 90 teeth). Setting seed 000's printed
values is accepted (a note is logged under logEvents); use it with dynamics.model = 0.
Baseline operating point (our choice; seed 000 states none): 1200 rpm, 20 kN resisting load.</p>
"#
        }
        "InvertedRollerScrew" => {
            r#"
<h2>Mechanism: inverted planetary roller screw (seeds 001/002)</h2>
<p>The nut is driven, the screw translates without rotating, gears on the screw mesh with the
roller gears, a cage with journal holes holds the rollers. Kinematics (seeds 001/002,
k_m = d_s/d_r): orbit omega_p = (k_m + 2) / (2 (k_m + 1)) omega_n; spin
omega_r = k_m (k_m + 2) / (2 (k_m + 1)) omega_n; screw speed v_sz = omega_n n_n P / (2 pi).</p>
<p>Design of seed 001 Table 1: 22.5/7.5/37.5 mm, P = 1.5 mm, starts 3/1/3, gears 45/15 teeth,
module 0.5 mm: 9 rollers by the rule below (10 would fit but cannot be equally spaced on 45
teeth). Seed 001's thread forces (about 3625 N per roller at 20 kN) suggest the paper used
about 8 rollers (20 kN / (8 cos 45 deg) = 3536 N); with 9 the frictionless normal force is
3149 N per roller and side (helix angle included), and the roller-level model, with friction,
gives about 3480 N on both sides (the validation below).
Baseline: 1200 rpm nut speed, 20 kN screw load ramped over the first nut revolution (0.1 s),
three nut revolutions in all (0.2 s): theory omega_p = 78.54 rad/s, omega_r = 235.62 rad/s,
v_sz = 90.00 mm/s (seed 001 Table 3 rounds them to 78.50, 235.50, 89.95).</p>
"#
        }
        _ => {
            r#"
<h2>Mechanism: two-stage planetary roller screw (seed 003)</h2>
<p>The primary screw is driven. Its hexagonal end turns the secondary hollow screw at the same
speed and guides it axially; the primary nut pushes the secondary hollow screw through a thrust
bearing; the secondary nut is fixed to the push rod. Both stages are standard PRSMs
(omega_c = omega_s d_s / (2 (d_s + d_r)), omega_R = (d_s + 2 d_r)/d_r omega_c), and the push rod
moves at the sum of both stages: v_N2 = v_N1 + v_N22 = omega_s n_s P / pi (seed 003).
The drive train has two stages in series: stage 1 moves the intermediate member (primary nut,
sleeve, secondary hollow screw: intermediate.mass), stage 2 the push rod (load.mass); the drive
torque sums both stages' reactions (the hexagon carries stage 2's). At roller level the secondary
screw is a body of its own (intermediate.secondaryScrewMass and secondaryScrewInertia, taken out
of intermediate.mass): the hexagon turns it through a torsion spring and damper
(intermediate.hexagonStiffness, hexagonDamping) and the primary nut pushes it through the thrust
bearing's axial spring and damper (bearingStiffness, bearingDamping), with the outputs
intermediate.hexagonTorque and bearingForce. Seed 003 gives no values: the defaults are
2000 N/um for the bearing and about G J / L of the hollow screw, 5e5 N m/rad, for the hexagon;
both stiffnesses 0 make the couplings rigid.</p>
<p>Design of seed 003 Table 1: stage 1 99/33/165 mm, stage 2 150/50/250 mm, P = 4 mm, starts
5/1/5, thread angle 90 deg. Seed 003 gives no gear module: 1 mm is assumed, giving 11 rollers in
stage 1 (165 ring teeth) and 10 in stage 2 (250 teeth) by the rule below. Baseline: 800 deg/s
(seed 003), 100 kN resisting load (our choice; seed 003 states none for its simulation), ramp
over the first revolution (0.9 s), three revolutions (2.7 s). Theory (seed 003 Table 2):
v_N1 = 44.44 mm/s, v_N2 = 88.89 mm/s, omega_c = 300 deg/s, omega_R = 1500 deg/s in both stages.</p>
"#
        }
    }
}

pub fn index_html(id: &str, plots: &[String]) -> String {
    let (name, desc, vars, exp): (&str, &str, &[VarInfo], DefaultExperiment) = match id {
        "RollerScrew" => (
            std_::MODEL_NAME,
            std_::DESCRIPTION,
            &std_::VARIABLES,
            std_::DEFAULT_EXPERIMENT,
        ),
        "InvertedRollerScrew" => (
            inv::MODEL_NAME,
            inv::DESCRIPTION,
            &inv::VARIABLES,
            inv::DEFAULT_EXPERIMENT,
        ),
        _ => (
            two::MODEL_NAME,
            two::DESCRIPTION,
            &two::VARIABLES,
            two::DEFAULT_EXPERIMENT,
        ),
    };
    let mut h = String::new();
    write!(
        h,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{id}: {name}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}}
table{{border-collapse:collapse;font-size:90%}}td,th{{border:1px solid #bbb;padding:2px 6px;vertical-align:top}}
th{{background:#eee}}pre{{background:#f6f6f6;padding:.5em}}</style></head><body>
<h1>{id}: {name}</h1>
<p>{}</p>
<p>FMI 2.0 Co-Simulation, one instance per importer call, many instances and threads allowed;
FMU state get/set and serialization supported (bit-identical restore).</p>
"#,
        esc(desc)
    )
    .unwrap();
    h.push_str(mechanism_text(id));
    h.push_str(COMMON_EQUATIONS);
    if id == "InvertedRollerScrew" {
        // Written by fmu-pack/case_matrix.py (the README's experiments command) and kept in
        // the repository; tests/test_case_matrix.py checks the claims that must hold.
        write!(
            h,
            "<h2>Validation: seed 002's case matrix against the paper</h2>\n\
             <p>Seven runs of Table 4 (300 to 1200 rpm at 20 kN; 5 to 20 kN at 1200 rpm), our numbers \
             beside the paper's Tables 3, 5 and 6 and its thread forces, and which trends hold \
             (plot: InvertedRollerScrew_case_matrix.png).</p>\n<pre>{}</pre>\n",
            esc(include_str!("../doc/validation.md"))
        )
        .unwrap();
    }
    writeln!(
        h,
        "<h2>Default experiment</h2><p>start {} s, stop {} s, communication step {} s. With no inputs set, \
         the start values of the inputs are the baseline operating point above, in speed-driven causality.</p>",
        exp.start, exp.stop, exp.step
    )
    .unwrap();
    for p in plots {
        let caption = if p.ends_with("_shares.png") {
            "Load share of each engaged thread at the baseline load (default design)"
        } else if p.ends_with("_stiffness.png") {
            "Axial stiffness of the threads against load (default design)"
        } else {
            "Default experiment"
        };
        let img = format!(
            "<img src=\"{}\" alt=\"{caption}\" style=\"max-width:100%\">",
            esc(p)
        );
        writeln!(
            h,
            "<figure>{img}<figcaption>{caption}</figcaption></figure>"
        )
        .unwrap();
    }
    h.push_str(
        "<h2>Ports</h2><table><tr><th>port</th><th>speed-driven</th><th>torque-driven</th></tr>\n",
    );
    h.push_str("<tr><td>drive</td><td>in: drive.speedCommand; out: drive.torque, drive.angle, drive.speed</td><td>in: drive.torqueCommand; out: drive.angle, drive.speed (drive.inertia integrated)</td></tr>\n");
    h.push_str("<tr><td>load</td><td colspan=2>in: load.force; out: load.position, load.velocity (load.mass)</td></tr></table>\n");
    h.push_str("<h2>Variables</h2>\n");
    for (group, doc) in GROUP_DOCS {
        let rows: Vec<&VarInfo> = vars.iter().filter(|v| v.group == *group).collect();
        if rows.is_empty() {
            continue;
        }
        write!(h, "<h3>{group}</h3><p>{}</p>\n<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>\n", esc(doc)).unwrap();
        for v in rows {
            let unit = if v.display_unit.is_empty() {
                v.unit.to_string()
            } else {
                format!("{} [{}]", v.unit, v.display_unit)
            };
            let start = v.start.map(|s| shown(v, s)).unwrap_or_else(|| {
                if v.causality == Causality::Output || v.causality == Causality::CalculatedParameter
                {
                    "calculated".into()
                } else {
                    String::new()
                }
            });
            let num = |x: Option<f64>| x.map(|x| format!("{x}")).unwrap_or_default();
            writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(v.name),
                v.vr,
                v.causality,
                v.variability,
                v.ty,
                esc(&unit),
                esc(&start),
                num(v.min),
                num(v.max),
                esc(v.description)
            )
            .unwrap();
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Sources</h2><ul><li>seed 000: nonlinear dynamics of planetary roller screws under coupled excitation (standard PRSM design)</li>\
<li>seeds 001/002: dynamic modelling of inverted planetary roller screws (kinematics, baseline, Tables 1 to 6)</li>\
<li>seed 003: two-stage planetary roller screw (kinematics, Tables 1 and 2, strength and buckling)</li>\
<li>reference/physics.md: collected formulas (kinematics, Hertz, STEP function)</li></ul>\n</body></html>\n");
    h
}
