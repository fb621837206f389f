//! A permanent-magnet synchronous servo motor with its current loops, as a plant of its own
//! (the `ServoMotor` FMU). The model knows nothing of FMI.
//!
//! Electrical part, rotor dq frame with the amplitude-invariant Park transform (Krause,
//! Wasynczuk, Sudhoff, "Analysis of Electric Machinery and Drive Systems", the
//! permanent-magnet AC machine in the rotor reference frame):
//!
//! ```text
//! L_d di_d/dt = v_d - R i_d + w_e L_q i_q
//! L_q di_q/dt = v_q - R i_q - w_e (L_d i_d + psi)          w_e = p w_m
//! T_e = 3/2 p (psi i_q + (L_d - L_q) i_d i_q)
//! P_el = 3/2 (v_d i_d + v_q i_q),  P_cu = 3/2 R (i_d^2 + i_q^2),  W_mag = 3/4 (L_d i_d^2 + L_q i_q^2)
//! ```
//!
//! so that P_el = P_cu + T_e w_m + dW_mag/dt (the power balance of the machine).
//!
//! Current controller, continuous time, PI per axis designed by pole-zero cancellation
//! (Schroeder, "Elektrische Antriebe - Regelung von Antriebssystemen", the current loop of
//! the synchronous machine; Krause et al.): K_p = L w_c, K_i = R w_c, so that with
//! the decoupling feedforward the closed loop is the first-order lag w_c / (s + w_c):
//!
//! ```text
//! v_d* = K_p,d e_d + x_d - w_e L_q i_q             e_d = 0 - i_d
//! v_q* = K_p,q e_q + x_q + w_e (L_d i_d + psi)     e_q = i_q,ref - i_q
//! ```
//!
//! (the feedforward terms only with `decoupling`). Voltage limit of space-vector PWM in its
//! linear range, |v_dq| <= V_dc / sqrt 3 (Schroeder; Krause et al.), with d-axis priority:
//! v_d = clamp(v_d*, V_max), v_q = clamp(v_q*, sqrt(V_max^2 - v_d^2)). Anti-windup by
//! back-calculation (Astrom and Hagglund, "Advanced PID Control", integrator windup) with the tracking
//! time T_t = T_i = K_p / K_i = L / R: dx/dt = K_i e + (v - v*) / T_i, which is
//! dx/dt = (v - ff - x) / T_i: the integrator is a first-order filter of the applied voltage
//! minus the feedforward (the PI's automatic-reset form), bounded by |v| + |ff| instead of
//! growing without bound; it settles on the resistive drop R i of the actual current. After
//! the saturation ends the integrator's offset from R i_ref is R (i - i_ref), which excites
//! the cancelled slow mode (time constant L / R) with only R / (K_p + R) of the current error
//! (1.4 % by default); a faster tracking time (T_t = 1 / w_c) would leave K_p e instead.
//!
//! Friction T_f(w) = b w + T_c w / sqrt(w^2 + w_s^2): viscous plus a Coulomb term smoothed
//! below the regularization speed w_s (an algebraic smooth sign: T_c sign(w) for |w| >> w_s,
//! slope T_c / w_s through zero; smooth, so the adaptive integrator needs no events).
//!
//! Mechanical part by causality ([`Mechanics`]):
//! - [`Mechanics::Rigid`]: the shaft's speed and angle are held inputs, no mechanical state;
//!   the shaft torque is T_e - T_f(w_in). The rotor inertia belongs to whoever integrates the
//!   shaft (add it to the driven mechanism's inertia).
//! - [`Mechanics::Compliant`]: the rotor is integrated, J dw_m/dt = T_e - T_f(w_m) - T_s,
//!   coupled to the input shaft by a spring-damper T_s = k (theta_m - theta_in) + c (w_m - w_in);
//!   within a call the input angle advances with the held input speed,
//!   theta_in(t) = theta_in,k + w_in,k (t - t_k).
//! - [`Mechanics::SpeedOutput`]: the rotor and the load inertia are integrated,
//!   (J + J_load) dw_m/dt = T_e - T_f(w_m) - T_load with the held load torque.
//!
//! Energy integrals are states (E_el, E_cu, E_fr, E_mech), so that, to the integrator's
//! accuracy, E_el = E_cu + E_fr + E_mech + (W - W_0) with W the stored energy: magnetic, plus
//! the kinetic 1/2 J w_m^2 (speed output: (J + J_load)) and the spring's 1/2 k dtheta^2 when
//! the rotor is integrated. E_fr includes the coupling damper's c (w_m - w_in)^2. A new input
//! angle at a communication point moves the spring's far end at once: the work that jump
//! does, the drop of the spring energy, is booked into E_mech (work delivered through the
//! shaft), so the balance holds across communication points too.
//!
//! One call of [`ServoMotorSim::step`]: inputs held, Dormand-Prince 5(4) with error control
//! from the current time to exactly `t_end` ([`crate::ode`]).

use crate::ode::codec;
use crate::ode::trajectory::Method;
use crate::ode::trajectory::Trajectory;
use crate::ode::{Counters, Nominal, OdeSystem, StepFailure};
use serde::{Deserialize, Serialize};

/// The motor shaft's causality and the parameters of its mechanical part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mechanics {
    /// Torque output, rigid coupling: speed and angle are inputs, no mechanical state.
    Rigid,
    /// Torque output through a spring-damper to the input shaft; the rotor is integrated.
    Compliant {
        /// Torsional stiffness k \[N m/rad\] (positive).
        stiffness: f64,
        /// Torsional damping c \[N m s/rad\] (non-negative).
        damping: f64,
    },
    /// Speed output: the load torque is an input; rotor plus load inertia integrated.
    SpeedOutput {
        /// Inertia rigidly on the shaft outside the motor \[kg m2\] (non-negative).
        load_inertia: f64,
    },
}

impl Mechanics {
    /// Whether the rotor's angle and speed are states.
    pub fn integrates_rotor(self) -> bool {
        !matches!(self, Mechanics::Rigid)
    }

    fn code(self) -> u8 {
        match self {
            Mechanics::Rigid => 0,
            Mechanics::Compliant { .. } => 1,
            Mechanics::SpeedOutput { .. } => 2,
        }
    }
}

/// The motor's parameters, SI units. Defaults: a motor sized for the inverted roller screw at
/// 1200 rpm against 20 kN (about 18.3 N m); see the FMU documentation for the sizing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameters {
    /// Pole pairs p \[-\] (default 4).
    pub pole_pairs: f64,
    /// Torque constant K_t = 3/2 p psi \[N m/A\] (default 1.6), q-current amplitude.
    pub torque_constant: f64,
    /// Phase resistance R \[Ohm\] (default 0.55).
    pub resistance: f64,
    /// d-axis inductance L_d \[H\] (default 6e-3).
    pub inductance_d: f64,
    /// q-axis inductance L_q \[H\] (default 6e-3).
    pub inductance_q: f64,
    /// Limit of the q-current reference |i_q,ref| \[A\] (default 35).
    pub current_limit: f64,
    /// DC-link voltage V_dc \[V\] (default 560); voltage limit V_dc / sqrt 3.
    pub dc_link_voltage: f64,
    /// Rotor inertia J \[kg m2\] (default 1.2e-3).
    pub rotor_inertia: f64,
    /// Viscous friction b \[N m s/rad\] (default 1e-3).
    pub viscous_friction: f64,
    /// Coulomb friction T_c \[N m\] (default 0.1).
    pub coulomb_friction: f64,
    /// Regularization speed w_s of the Coulomb term \[rad/s\] (default 0.5).
    pub coulomb_speed: f64,
    /// Current-loop bandwidth w_c \[rad/s\] (default 2 pi 1000).
    pub bandwidth: f64,
    /// Decoupling feedforward of the speed-voltages (default true).
    pub decoupling: bool,
    /// Back-calculation anti-windup (default true; off only to show what it prevents).
    pub anti_windup: bool,
    /// The command is the q-current reference \[A\] (true) or a torque \[N m\] (false, default).
    pub command_is_current: bool,
    /// The shaft's causality (default rigid torque output).
    pub mechanics: Mechanics,
}

impl Default for Parameters {
    fn default() -> Self {
        Parameters {
            pole_pairs: 4.0,
            torque_constant: 1.6,
            resistance: 0.55,
            inductance_d: 6e-3,
            inductance_q: 6e-3,
            current_limit: 35.0,
            dc_link_voltage: 560.0,
            rotor_inertia: 1.2e-3,
            viscous_friction: 1e-3,
            coulomb_friction: 0.1,
            coulomb_speed: 0.5,
            bandwidth: std::f64::consts::TAU * 1000.0,
            decoupling: true,
            anti_windup: true,
            command_is_current: false,
            mechanics: Mechanics::Rigid,
        }
    }
}

impl Parameters {
    /// Permanent-magnet flux linkage psi = 2 K_t / (3 p) \[Wb\] (from T_e = 3/2 p psi i_q).
    pub fn flux_linkage(&self) -> f64 {
        2.0 * self.torque_constant / (3.0 * self.pole_pairs)
    }

    /// Voltage limit |v_dq| <= V_dc / sqrt 3 (space-vector PWM, linear range) \[V\].
    pub fn voltage_limit(&self) -> f64 {
        self.dc_link_voltage / 3f64.sqrt()
    }

    /// Proportional gains K_p = L w_c of the d and q loops \[V/A\] (pole-zero cancellation).
    pub fn proportional_gains(&self) -> (f64, f64) {
        (
            self.inductance_d * self.bandwidth,
            self.inductance_q * self.bandwidth,
        )
    }

    /// Integral gain K_i = R w_c of both loops \[V/(A s)\] (pole-zero cancellation).
    pub fn integral_gain(&self) -> f64 {
        self.resistance * self.bandwidth
    }

    /// Friction torque T_f(w) = b w + T_c w / sqrt(w^2 + w_s^2) \[N m\].
    pub fn friction(&self, w: f64) -> f64 {
        let coulomb = if self.coulomb_friction == 0.0 {
            0.0
        } else {
            self.coulomb_friction * w / (w * w + self.coulomb_speed * self.coulomb_speed).sqrt()
        };
        self.viscous_friction * w + coulomb
    }

    /// The q-current reference from a command: torque / K_t (or the current itself), limited
    /// to the current limit \[A\].
    pub fn current_reference(&self, u: &Inputs) -> f64 {
        let raw = if self.command_is_current {
            u.current_command
        } else {
            u.torque_command / self.torque_constant
        };
        raw.clamp(-self.current_limit, self.current_limit)
    }

    /// Inertia integrated with the rotor \[kg m2\] (0 when not integrated).
    pub fn integrated_inertia(&self) -> f64 {
        match self.mechanics {
            Mechanics::Rigid => 0.0,
            Mechanics::Compliant { .. } => self.rotor_inertia,
            Mechanics::SpeedOutput { load_inertia } => self.rotor_inertia + load_inertia,
        }
    }
}

/// The inputs, held over a call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Torque command \[N m\] (unless the command is a current).
    pub torque_command: f64,
    /// q-current command \[A\] (when the command is a current).
    pub current_command: f64,
    /// Input shaft speed \[rad/s\] (torque output).
    pub speed: f64,
    /// Input shaft angle \[rad\] (torque output).
    pub angle: f64,
    /// Load torque the shaft takes \[N m\] (speed output).
    pub load_torque: f64,
}

/// Error control and limits of one call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Relative tolerance; absolute: this times each state's scale (1 A, 1 V, 1 J, 1 rad,
    /// 1 rad/s) \[-\].
    pub relative_tolerance: f64,
    /// Steps (accepted plus rejected) per call \[-\].
    pub max_steps: u64,
    /// Wall-clock limit per call \[s\] (0: none).
    pub max_wall_time: f64,
}

impl Settings {
    /// The integrator's settings: no largest step, no step floor but where the time rounds,
    /// at least one step per call.
    fn integrator(&self) -> crate::ode::Settings {
        crate::ode::Settings {
            relative_tolerance: self.relative_tolerance,
            max_step: f64::INFINITY,
            fixed_step: 0.0,
            min_step: 0.0,
            max_steps: self.max_steps.max(1),
            max_wall_time: self.max_wall_time,
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            relative_tolerance: 1e-8,
            max_steps: 1_000_000,
            max_wall_time: 20.0,
        }
    }
}

// State layout.
const ID: usize = 0;
const IQ: usize = 1;
const XD: usize = 2;
const XQ: usize = 3;
const EEL: usize = 4;
const ECU: usize = 5;
const EFR: usize = 6;
const EME: usize = 7;
const TH: usize = 8;
const OM: usize = 9;
/// Largest state dimension (rotor integrated).
const DIM: usize = 10;

/// Everything the motor computes at one instant (state, inputs, input angle).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Snapshot {
    /// d and q currents \[A\].
    pub current_d: f64,
    /// q current \[A\].
    pub current_q: f64,
    /// q-current reference after the limit \[A\].
    pub current_reference: f64,
    /// Applied d voltage (after the limit) \[V\].
    pub voltage_d: f64,
    /// Applied q voltage (after the limit) \[V\].
    pub voltage_q: f64,
    /// The controller's unlimited d voltage \[V\].
    pub demand_d: f64,
    /// The controller's unlimited q voltage \[V\].
    pub demand_q: f64,
    /// Whether the voltage limit cuts the controller's demand.
    pub saturated: bool,
    /// Air-gap torque T_e \[N m\].
    pub electromagnetic_torque: f64,
    /// Friction torque at the rotor speed \[N m\].
    pub friction_torque: f64,
    /// Torque the motor delivers at the shaft port \[N m\] (speed output: the load torque).
    pub shaft_torque: f64,
    /// Rotor speed w_m \[rad/s\].
    pub rotor_speed: f64,
    /// Rotor angle \[rad\].
    pub rotor_angle: f64,
    /// Speed of the shaft port: the input speed (torque output) or the rotor's \[rad/s\].
    pub port_speed: f64,
    /// Electrical power 3/2 (v_d i_d + v_q i_q) \[W\].
    pub electrical_power: f64,
    /// Copper loss 3/2 R (i_d^2 + i_q^2) \[W\].
    pub copper_loss: f64,
    /// Friction loss T_f w_m plus the coupling damper's c (w_m - w_in)^2 \[W\].
    pub friction_loss: f64,
    /// Mechanical power delivered at the shaft port, shaft torque x port speed \[W\].
    pub mechanical_power: f64,
    /// Stored energy: magnetic, kinetic and spring \[J\].
    pub stored_energy: f64,
}

/// Evaluates the motor at (y, inputs) with the input angle `angle_in`.
fn evaluate(p: &Parameters, u: &Inputs, angle_in: f64, y: &[f64]) -> Snapshot {
    let (i_d, i_q) = (y[ID], y[IQ]);
    let (rotor_speed, rotor_angle) = if p.mechanics.integrates_rotor() {
        (y[OM], y[TH])
    } else {
        (u.speed, angle_in)
    };
    let w_e = p.pole_pairs * rotor_speed;
    let psi = p.flux_linkage();
    let (kp_d, kp_q) = p.proportional_gains();
    let i_ref = p.current_reference(u);
    // PI per axis (pole-zero cancellation), i_d reference 0, plus the decoupling
    // feedforward (Krause et al.; Schroeder).
    let (ff_d, ff_q) = if p.decoupling {
        (
            -w_e * p.inductance_q * i_q,
            w_e * (p.inductance_d * i_d + psi),
        )
    } else {
        (0.0, 0.0)
    };
    let demand_d = kp_d * (0.0 - i_d) + y[XD] + ff_d;
    let demand_q = kp_q * (i_ref - i_q) + y[XQ] + ff_q;
    // |v| <= V_dc / sqrt 3 with d-axis priority.
    let v_max = p.voltage_limit();
    let voltage_d = demand_d.clamp(-v_max, v_max);
    let vq_max = (v_max * v_max - voltage_d * voltage_d).max(0.0).sqrt();
    let voltage_q = demand_q.clamp(-vq_max, vq_max);
    let saturated = voltage_d != demand_d || voltage_q != demand_q;
    // Krause et al.: T_e = 3/2 p (psi i_q + (L_d - L_q) i_d i_q).
    let electromagnetic_torque =
        1.5 * p.pole_pairs * (psi * i_q + (p.inductance_d - p.inductance_q) * i_d * i_q);
    let friction_torque = p.friction(rotor_speed);
    let magnetic = 0.75 * (p.inductance_d * i_d * i_d + p.inductance_q * i_q * i_q);
    let (shaft_torque, port_speed, damper_loss, mechanical_stored) = match p.mechanics {
        Mechanics::Rigid => (electromagnetic_torque - friction_torque, u.speed, 0.0, 0.0),
        Mechanics::Compliant { stiffness, damping } => {
            let twist = rotor_angle - angle_in;
            let slip = rotor_speed - u.speed;
            (
                stiffness * twist + damping * slip,
                u.speed,
                damping * slip * slip,
                0.5 * p.rotor_inertia * rotor_speed * rotor_speed + 0.5 * stiffness * twist * twist,
            )
        }
        Mechanics::SpeedOutput { .. } => (
            u.load_torque,
            rotor_speed,
            0.0,
            0.5 * p.integrated_inertia() * rotor_speed * rotor_speed,
        ),
    };
    Snapshot {
        current_d: i_d,
        current_q: i_q,
        current_reference: i_ref,
        voltage_d,
        voltage_q,
        demand_d,
        demand_q,
        saturated,
        electromagnetic_torque,
        friction_torque,
        shaft_torque,
        rotor_speed,
        rotor_angle,
        port_speed,
        electrical_power: 1.5 * (voltage_d * i_d + voltage_q * i_q),
        copper_loss: 1.5 * p.resistance * (i_d * i_d + i_q * i_q),
        friction_loss: friction_torque * rotor_speed + damper_loss,
        mechanical_power: shaft_torque * port_speed,
        stored_energy: magnetic + mechanical_stored,
    }
}

/// The equations of one call: inputs held, the input angle advancing with the held speed.
struct Equations<'a> {
    p: &'a Parameters,
    u: &'a Inputs,
    /// Input angle at `t0` \[rad\].
    angle0: f64,
    t0: f64,
}

impl OdeSystem for Equations<'_> {
    fn dim(&self) -> usize {
        if self.p.mechanics.integrates_rotor() {
            DIM
        } else {
            EME + 1
        }
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let p = self.p;
        let angle_in = self.angle0 + self.u.speed * (t - self.t0);
        let s = evaluate(p, self.u, angle_in, y);
        let w_e = p.pole_pairs * s.rotor_speed;
        let psi = p.flux_linkage();
        // Krause et al., the PMSM voltage equations in the rotor frame.
        dy[ID] = (s.voltage_d - p.resistance * s.current_d + w_e * p.inductance_q * s.current_q)
            / p.inductance_d;
        dy[IQ] =
            (s.voltage_q - p.resistance * s.current_q - w_e * (p.inductance_d * s.current_d + psi))
                / p.inductance_q;
        // PI integrators with back-calculation (Astrom and Hagglund) of tracking time
        // T_t = T_i = L / R: dx/dt = (v - ff - x) / T_i in saturation, the PI's automatic
        // reset form (the integrator filters the applied voltage).
        let ki = p.integral_gain();
        let (aw_d, aw_q) = if p.anti_windup {
            (p.resistance / p.inductance_d, p.resistance / p.inductance_q)
        } else {
            (0.0, 0.0)
        };
        dy[XD] = ki * (0.0 - s.current_d) + aw_d * (s.voltage_d - s.demand_d);
        dy[XQ] = ki * (s.current_reference - s.current_q) + aw_q * (s.voltage_q - s.demand_q);
        dy[EEL] = s.electrical_power;
        dy[ECU] = s.copper_loss;
        dy[EFR] = s.friction_loss;
        dy[EME] = s.mechanical_power;
        if p.mechanics.integrates_rotor() {
            // Newton's law for the rotor (and the load inertia when the speed is the output).
            let load = match p.mechanics {
                Mechanics::SpeedOutput { .. } => self.u.load_torque,
                _ => s.shaft_torque,
            };
            dy[TH] = s.rotor_speed;
            dy[OM] = (s.electromagnetic_torque - s.friction_torque - load) / p.integrated_inertia();
        }
    }
}

impl Nominal for Equations<'_> {
    fn nominal(&self, _i: usize) -> f64 {
        // 1 A, 1 V, 1 J, 1 rad, 1 rad/s.
        1.0
    }
}

/// The motor's state and its integrator.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ServoMotorSim {
    /// Time and state vector, with the integrator.
    traj: Trajectory,
    /// Mechanics the state was built for (its code must match at every call).
    mechanics: u8,
    /// The inputs of the last call (or of the start).
    held: Inputs,
    /// Input angle at the start of the last call \[rad\].
    held_angle: f64,
    /// Time the last call started \[s\].
    held_time: f64,
    /// Stored energy at the start \[J\].
    pub stored_at_start: f64,
}

impl ServoMotorSim {
    /// At rest electrically (currents and integrators zero) at time t0; with the compliant
    /// coupling the rotor starts with the input shaft's angle and speed (unstrained), with the
    /// speed output at rest at angle 0.
    pub fn new(p: &Parameters, t0: f64, u: &Inputs) -> ServoMotorSim {
        let mut y = [0.0; DIM];
        if let Mechanics::Compliant { .. } = p.mechanics {
            y[TH] = u.angle;
            y[OM] = u.speed;
        }
        let mut traj = Trajectory::new(DIM, Method::Dopri5, Settings::default().integrator());
        traj.restart(t0);
        traj.state_mut().copy_from_slice(&y);
        let mut s = ServoMotorSim {
            traj,
            mechanics: p.mechanics.code(),
            held: *u,
            held_angle: u.angle,
            held_time: t0,
            stored_at_start: 0.0,
        };
        s.stored_at_start = s.outputs(p, u).stored_energy;
        s
    }

    /// Integrator counters since the start.
    pub fn counters(&self) -> Counters {
        self.traj.counters().0
    }

    /// Time \[s\].
    pub fn time(&self) -> f64 {
        self.traj.time()
    }

    /// The input angle the motor assumes now: the held one advanced with the held speed when
    /// `u` is the held input (not set since the last call), otherwise `u`'s.
    fn angle_in(&self, u: &Inputs) -> f64 {
        if u.angle.to_bits() == self.held.angle.to_bits()
            && u.speed.to_bits() == self.held.speed.to_bits()
        {
            self.held_angle + self.held.speed * (self.time() - self.held_time)
        } else {
            u.angle
        }
    }

    /// The motor's quantities now, with the inputs `u`.
    pub fn outputs(&self, p: &Parameters, u: &Inputs) -> Snapshot {
        evaluate(p, u, self.angle_in(u), self.traj.state())
    }

    /// Energy integrals since the start with the inputs `u`: (electrical, copper, friction,
    /// mechanical) \[J\]. The mechanical work includes that of a new input angle (compliant
    /// coupling), which the next call books, so the balance holds whenever it is read.
    pub fn energies(&self, p: &Parameters, u: &Inputs) -> (f64, f64, f64, f64) {
        (
            self.traj.state()[EEL],
            self.traj.state()[ECU],
            self.traj.state()[EFR],
            self.traj.state()[EME] + self.angle_jump_work(p, u),
        )
    }

    /// Work delivered when the spring's far end jumps from the angle the motor assumes to
    /// the input's (compliant coupling; 0 otherwise): the spring energy the jump frees \[J\].
    fn angle_jump_work(&self, p: &Parameters, u: &Inputs) -> f64 {
        match p.mechanics {
            Mechanics::Compliant { stiffness, .. } => {
                let assumed = self.held_angle + self.held.speed * (self.time() - self.held_time);
                let (a, b) = (
                    self.traj.state()[TH] - assumed,
                    self.traj.state()[TH] - self.angle_in(u),
                );
                0.5 * stiffness * (a * a - b * b)
            }
            _ => 0.0,
        }
    }

    /// Whether this state was built for the causality of `p`.
    pub fn built_for(&self, p: &Parameters) -> bool {
        p.mechanics.code() == self.mechanics
    }

    /// Advances to exactly `t_end` with the inputs `u` held. On failure the state is the last
    /// good one, at the failure's `last_good_time`.
    pub fn step(
        &mut self,
        p: &Parameters,
        s: &Settings,
        u: &Inputs,
        t_end: f64,
    ) -> Result<(), StepFailure> {
        assert_eq!(
            p.mechanics.code(),
            self.mechanics,
            "the shaft causality is structural"
        );
        let angle_new = self.angle_in(u);
        // The spring's far end jumps from the angle assumed to the new input: the work of
        // that jump (the spring energy it frees) is delivered through the shaft.
        self.traj.state_mut()[EME] += self.angle_jump_work(p, u);
        self.held = *u;
        self.held_angle = angle_new;
        self.held_time = self.time();
        if t_end <= self.time() {
            return Ok(());
        }
        let sys = Equations {
            p,
            u,
            angle0: angle_new,
            t0: self.time(),
        };
        self.traj.set_settings(s.integrator());
        self.traj.advance(&sys, t_end, &mut |_, _| {}).map(|_| ())
    }

    /// Appends the state (the codec's format: the trajectory, the causality code, the held
    /// inputs, the stored energy at the start).
    pub fn save(&self, out: &mut Vec<u8>) {
        codec::put(out, self);
    }

    /// A state written by [`ServoMotorSim::save`], checked: a causality code in range, the
    /// trajectory's dimension and step control, finite values.
    pub fn load(bytes: &mut &[u8]) -> Result<ServoMotorSim, String> {
        let saved: ServoMotorSim = codec::take(bytes)?;
        if saved.mechanics > 2 {
            return Err(format!(
                "bad servo motor causality code {}",
                saved.mechanics
            ));
        }
        let mut traj = Trajectory::new(DIM, Method::Dopri5, Settings::default().integrator());
        traj.restore(saved.traj)?;
        let h = &saved.held;
        let r = [
            h.torque_command,
            h.current_command,
            h.speed,
            h.angle,
            h.load_torque,
            saved.held_angle,
            saved.held_time,
            saved.stored_at_start,
        ];
        if !r.iter().all(|x| x.is_finite()) {
            return Err("servo motor state holds invalid values".into());
        }
        Ok(ServoMotorSim { traj, ..saved })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(sim: &mut ServoMotorSim, p: &Parameters, u: &Inputs, t_end: f64, dt: f64) {
        let s = Settings {
            relative_tolerance: 1e-10,
            ..Settings::default()
        };
        let t0 = sim.time();
        let n = ((t_end - t0) / dt).round() as usize;
        for k in 1..=n {
            sim.step(p, &s, u, t0 + k as f64 * dt).unwrap();
        }
    }

    /// Locked rotor, no voltage limit: with pole-zero cancellation the closed current loop is
    /// w_c / (s + w_c), i_q(t) = i_ref (1 - exp(-w_c t)), and i_d stays 0.
    #[test]
    fn locked_rotor_current_follows_the_first_order_closed_form() {
        let p = Parameters {
            dc_link_voltage: 1e5,
            ..Parameters::default()
        };
        let u = Inputs {
            torque_command: 18.0,
            ..Inputs::default()
        };
        let i_ref = 18.0 / 1.6;
        let mut sim = ServoMotorSim::new(&p, 0.0, &u);
        let s = Settings {
            relative_tolerance: 1e-10,
            ..Settings::default()
        };
        let mut worst: f64 = 0.0;
        for k in 1..=200 {
            let t = k as f64 * 2e-5;
            sim.step(&p, &s, &u, t).unwrap();
            let o = sim.outputs(&p, &u);
            let exact = i_ref * (1.0 - (-p.bandwidth * t).exp());
            worst = worst.max((o.current_q - exact).abs() / i_ref);
            assert!(o.current_d.abs() < 1e-12, "{}", o.current_d);
            assert!(!o.saturated);
        }
        assert!(worst < 1e-6, "{worst:e}");
    }

    const TIGHT: Settings = Settings {
        relative_tolerance: 1e-10,
        max_steps: 1_000_000,
        max_wall_time: 0.0,
    };

    /// Residual of E_el = E_cu + E_fr + E_mech + (W - W_0), with the energies read as an
    /// importer would, and the electrical energy.
    fn balance(sim: &ServoMotorSim, p: &Parameters, u: &Inputs) -> (f64, f64) {
        let (el, cu, fr, me) = sim.energies(p, u);
        let stored = sim.outputs(p, u).stored_energy;
        (el - cu - fr - me - (stored - sim.stored_at_start), el)
    }

    /// Constant speed, steady state: the integrators hold the resistive drop, and the
    /// voltages are the machine's steady-state equations, by hand (Krause et al.):
    /// v_q = R i_q + w_e psi, v_d = -w_e L_q i_q; torque K_t i_q; the rigid shaft torque is
    /// K_t i_q - b w - T_c w / sqrt(w^2 + w_s^2). With and without the decoupling
    /// feedforward (without it the integrators take the speed voltages over).
    #[test]
    fn constant_speed_steady_state_matches_the_machine_equations() {
        for decoupling in [true, false] {
            let p = Parameters {
                decoupling,
                inductance_q: 8e-3,
                ..Parameters::default()
            };
            let w = 125.66;
            let u = Inputs {
                torque_command: 18.3,
                speed: w,
                angle: 0.3,
                ..Inputs::default()
            };
            let mut sim = ServoMotorSim::new(&p, 0.0, &u);
            // The slowest mode without decoupling: the cancelled pole R / L (10.9 ms).
            run(&mut sim, &p, &u, 0.4, 1e-3);
            let o = sim.outputs(&p, &u);
            let i_q = 18.3 / 1.6;
            let w_e = 4.0 * w;
            let psi = 2.0 * 1.6 / 12.0;
            let tol = 1e-7;
            assert!(
                (o.current_q - i_q).abs() < tol * i_q,
                "{decoupling}: {}",
                o.current_q
            );
            assert!(
                o.current_d.abs() < tol * i_q,
                "{decoupling}: {}",
                o.current_d
            );
            let v_q = 0.55 * i_q + w_e * psi;
            let v_d = -w_e * 8e-3 * i_q;
            assert!(
                (o.voltage_q - v_q).abs() < 1e-6 * v_q,
                "{} {v_q}",
                o.voltage_q
            );
            assert!(
                (o.voltage_d - v_d).abs() < 1e-6 * v_d.abs(),
                "{} {v_d}",
                o.voltage_d
            );
            assert!(!o.saturated);
            assert!((o.electromagnetic_torque - 18.3).abs() < 1e-6);
            let friction = 1e-3 * w + 0.1 * w / (w * w + 0.25f64).sqrt();
            assert!(
                (o.shaft_torque - (1.6 * o.current_q - friction)).abs() < 1e-9,
                "{} {}",
                o.shaft_torque,
                1.6 * o.current_q - friction
            );
            // Power: electrical = copper + air gap in the steady state.
            let air_gap = 18.3 * w;
            assert!((o.electrical_power - (1.5 * 0.55 * i_q * i_q + air_gap)).abs() < 1e-3);
            assert_eq!(o.rotor_speed, w);
        }
    }

    /// Above the base speed the back-EMF alone exceeds V_dc / sqrt 3: the current cannot
    /// follow, |v| stays on the limit, and the integrators (automatic reset) stay bounded by
    /// |v| + |ff|; when the speed drops the current is back on its reference within 5 ms.
    /// Without the anti-windup the same run is still off by more than the reference itself.
    #[test]
    fn at_the_voltage_limit_nothing_winds_up_and_the_current_recovers() {
        let recovery = |anti_windup: bool| -> f64 {
            let p = Parameters {
                anti_windup,
                ..Parameters::default()
            };
            let v_max = p.voltage_limit();
            // 330 rad/s: back-EMF w_e psi = 352 V > 323 V.
            let mut u = Inputs {
                torque_command: 18.0,
                speed: 330.0,
                ..Inputs::default()
            };
            assert!(4.0 * 330.0 * p.flux_linkage() > v_max);
            let mut sim = ServoMotorSim::new(&p, 0.0, &u);
            let mut saturated = 0;
            for k in 1..=200 {
                sim.step(&p, &TIGHT, &u, k as f64 * 1e-4).unwrap();
                let o = sim.outputs(&p, &u);
                if o.saturated {
                    saturated += 1;
                    let v = o.voltage_d.hypot(o.voltage_q);
                    assert!((v - v_max).abs() < 1e-12 * v_max, "{v} {v_max}");
                }
                if anti_windup {
                    // |x| <= |v| + |ff| (+ the settling of the filter from its start).
                    let w_e = 4.0 * 330.0;
                    let ff_d = w_e * 6e-3 * o.current_q.abs();
                    let ff_q = w_e * (6e-3 * o.current_d.abs() + p.flux_linkage());
                    assert!(
                        sim.traj.state()[XD].abs() <= v_max + ff_d,
                        "{}",
                        sim.traj.state()[XD]
                    );
                    assert!(
                        sim.traj.state()[XQ].abs() <= v_max + ff_q,
                        "{}",
                        sim.traj.state()[XQ]
                    );
                }
            }
            assert!(saturated > 150, "{saturated}");
            let i_ref = 18.0 / 1.6;
            let o = sim.outputs(&p, &u);
            assert!((o.current_q - i_ref).abs() > 0.1 * i_ref, "it followed");
            // The speed drops to 100 rad/s (w_e psi = 107 V): 5 ms later.
            u.speed = 100.0;
            run(&mut sim, &p, &u, 0.025, 1e-4);
            let o = sim.outputs(&p, &u);
            ((o.current_q - i_ref).abs() + o.current_d.abs()) / i_ref
        };
        let with = recovery(true);
        assert!(with < 1e-3, "{with:e}");
        let without = recovery(false);
        assert!(without > 1.0, "{without:e}");
    }

    /// Speed output without load: J dw/dt = T_e - b w with T_e = K_t i_ref (1 - exp(-w_c t))
    /// (the decoupled current loop is first order at any speed): w = T/b (1 - e^(-beta t))
    /// + C (e^(-w_c t) - e^(-beta t)), beta = b / J, C = T / (J (w_c - beta)).
    #[test]
    fn speed_output_no_load_acceleration_matches_the_closed_form() {
        let p = Parameters {
            viscous_friction: 0.05,
            coulomb_friction: 0.0,
            mechanics: Mechanics::SpeedOutput { load_inertia: 2e-4 },
            ..Parameters::default()
        };
        let u = Inputs {
            torque_command: 5.0,
            ..Inputs::default()
        };
        let (t0, j, b, a) = (5.0, 1.4e-3, 0.05, p.bandwidth);
        let beta = b / j;
        let c = t0 / (j * (a - beta));
        let mut sim = ServoMotorSim::new(&p, 0.0, &u);
        let mut worst: f64 = 0.0;
        for k in 1..=200 {
            let t = k as f64 * 5e-4;
            sim.step(&p, &TIGHT, &u, t).unwrap();
            let o = sim.outputs(&p, &u);
            let w = t0 / b * (1.0 - (-beta * t).exp()) + c * ((-a * t).exp() - (-beta * t).exp());
            worst = worst.max((o.rotor_speed - w).abs() / (t0 / b));
            assert!(!o.saturated);
            assert_eq!(o.port_speed, o.rotor_speed);
        }
        // 0.1 s = 3.6 mechanical time constants J / b: 97.2 % of the final 100 rad/s.
        let w_end = sim.outputs(&p, &u).rotor_speed;
        assert!(w_end > 97.0, "{w_end}");
        assert!(worst < 1e-8, "{worst:e}");
    }

    /// Compliant coupling against a fixed input angle, no friction, no command: the rotor
    /// swings at sqrt(k / J) (the decoupled current loop keeps the currents at zero). The
    /// input angle steps by 1 mrad after the start; the period is measured from the
    /// interpolated crossings of the spring's rest angle.
    #[test]
    fn compliant_coupling_oscillates_at_the_spring_inertia_frequency() {
        let k = 1e3;
        let p = Parameters {
            viscous_friction: 0.0,
            coulomb_friction: 0.0,
            mechanics: Mechanics::Compliant {
                stiffness: k,
                damping: 0.0,
            },
            ..Parameters::default()
        };
        let mut u = Inputs {
            torque_command: 0.0,
            ..Inputs::default()
        };
        let mut sim = ServoMotorSim::new(&p, 0.0, &u);
        u.angle = 1e-3;
        let dt = 2e-6;
        let (mut crossings, mut prev) = (Vec::new(), -1e-3);
        for n in 1..=50_000 {
            let t = n as f64 * dt;
            sim.step(&p, &TIGHT, &u, t).unwrap();
            let x = sim.outputs(&p, &u).rotor_angle - 1e-3;
            if prev < 0.0 && x >= 0.0 {
                crossings.push(t - dt * x / (x - prev));
            }
            prev = x;
        }
        let periods = (crossings.len() - 1) as f64;
        let period = (crossings.last().unwrap() - crossings[0]) / periods;
        let w = std::f64::consts::TAU / period;
        let exact = (k / 1.2e-3f64).sqrt();
        eprintln!("{periods} periods, w = {w} against {exact}");
        assert!(periods >= 10.0);
        assert!((w / exact - 1.0).abs() < 1e-3, "{w} {exact}");
        let (r, el) = balance(&sim, &p, &u);
        assert!(r.abs() < 1e-9, "{r:e} of {el:e}");
    }

    /// Electrical energy = copper + friction + mechanical + stored change, to 1e-8 of the
    /// electrical energy, in every causality, with inputs that change at every communication
    /// point (the compliant coupling's input angle does not follow its speed exactly, so the
    /// jumps' work is booked too).
    #[test]
    fn the_energy_balance_closes_in_every_causality() {
        let cases = [
            Mechanics::Rigid,
            Mechanics::Compliant {
                stiffness: 5e3,
                damping: 0.5,
            },
            Mechanics::SpeedOutput { load_inertia: 2e-4 },
        ];
        for mechanics in cases {
            let p = Parameters {
                mechanics,
                inductance_q: 7e-3,
                ..Parameters::default()
            };
            let mut u = Inputs::default();
            let mut sim = ServoMotorSim::new(&p, 0.0, &u);
            let dt = 1e-4;
            for n in 1..=1000 {
                let t = n as f64 * dt;
                u.torque_command = 20.0 * (60.0 * t).sin();
                u.speed = 100.0 * (30.0 * t).sin();
                // Not the integral of the speed: the angle input jumps against the held speed.
                u.angle = -100.0 / 30.0 * (30.0 * t).cos() + 1e-3 * (n % 3) as f64;
                u.load_torque = 5.0 * (40.0 * t).cos();
                sim.step(&p, &TIGHT, &u, t).unwrap();
                // Read before and after the next inputs are set: the balance holds both ways.
                let (r, el) = balance(&sim, &p, &u);
                assert!(
                    r.abs() < 1e-8 * el.abs().max(1.0),
                    "{mechanics:?} {t}: {r:e}"
                );
            }
            let (r, el) = balance(&sim, &p, &u);
            eprintln!("{mechanics:?}: residual {r:e} of {el:e} J");
            assert!(
                el.abs() > 1.0 && r.abs() < 1e-8 * el.abs(),
                "{mechanics:?}: {r:e} of {el}"
            );
            let (_, cu, fr, me) = sim.energies(&p, &u);
            assert!(cu > 0.0 && fr > 0.0 && me.abs() > 0.0);
        }
    }

    /// A saved state continues bit for bit; truncated or corrupt states are refused.
    #[test]
    fn a_saved_state_continues_bit_for_bit_and_truncated_ones_are_refused() {
        let p = Parameters {
            mechanics: Mechanics::Compliant {
                stiffness: 1e4,
                damping: 1.0,
            },
            ..Parameters::default()
        };
        let mut u = Inputs {
            torque_command: 10.0,
            speed: 50.0,
            ..Inputs::default()
        };
        let mut sim = ServoMotorSim::new(&p, 0.0, &u);
        run(&mut sim, &p, &u, 0.01, 1e-4);
        u.angle = 0.4;
        let mut bytes = Vec::new();
        sim.save(&mut bytes);
        let mut b = &bytes[..];
        let mut copy = ServoMotorSim::load(&mut b).unwrap();
        assert!(b.is_empty());
        assert!(copy.built_for(&p) && !copy.built_for(&Parameters::default()));
        for s in [&mut sim, &mut copy] {
            run(s, &p, &u, 0.02, 1e-4);
        }
        assert!(sim
            .traj
            .state()
            .iter()
            .zip(copy.traj.state())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(sim.counters(), copy.counters());
        assert_eq!(sim.time().to_bits(), copy.time().to_bits());
        for cut in 0..bytes.len() {
            assert!(ServoMotorSim::load(&mut &bytes[..cut]).is_err(), "{cut}");
        }
        let mut bad = bytes.clone();
        bad[0] = 3;
        assert!(ServoMotorSim::load(&mut &bad[..]).is_err());
        let mut bad = bytes.clone();
        bad[1..9].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
        assert!(ServoMotorSim::load(&mut &bad[..]).is_err());
    }

    /// The calculated quantities and the current reference's limit.
    #[test]
    fn derived_parameters_and_the_current_limit() {
        let p = Parameters::default();
        assert!((p.flux_linkage() - 0.8 / 3.0).abs() < 1e-15);
        assert!((p.voltage_limit() - 323.316_151_5).abs() < 1e-6);
        let u = Inputs {
            torque_command: 100.0,
            current_command: -50.0,
            ..Inputs::default()
        };
        assert_eq!(p.current_reference(&u), 35.0);
        let q = Parameters {
            command_is_current: true,
            ..p
        };
        assert_eq!(q.current_reference(&u), -35.0);
        assert!((p.friction(0.5) - (5e-4 + 0.1 / 2f64.sqrt())).abs() < 1e-15);
        assert_eq!(p.friction(0.0), 0.0);
        assert!((p.friction(-1e6) + 1e3 + 0.1).abs() < 1e-6);
    }
}
