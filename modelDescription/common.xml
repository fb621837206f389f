<?xml version="1.0" encoding="UTF-8"?>
<!--
  Variable tables shared by all roller screw FMUs: the single source of truth for value
  references, modelDescription.xml, the get/set dispatch, the Rust parameter structs and the
  documentation. build.rs reads this file and one file per FMU (RollerScrew.xml, ...).

  <Group> becomes one Rust struct (fields: snake_case of the variable names); an FMU file
  places a group with a name prefix. start values may carry a display unit ("1200 rpm"),
  converted to SI by the UnitDefinitions below. inputs lists the inputs an output depends on
  directly at a communication point (its <Outputs> dependencies); initial lists the further
  knowns (inputs, parameters) it depends on at initialization (<InitialUnknowns> lists both).
  A name resolves inside the same group instance; /name is a full name; @Group stands for
  every parameter of every instance of that group.
-->
<Tables>
  <UnitDefinitions>
    <Unit name="m" m="1">
      <Display name="mm" factor="1000"/>
      <Display name="um" factor="1e6"/>
    </Unit>
    <Unit name="m/s" m="1" s="-1">
      <Display name="mm/s" factor="1000"/>
    </Unit>
    <Unit name="rad" rad="1">
      <Display name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s" rad="1" s="-1">
      <Display name="rpm" factor="9.549296585513721"/>
      <Display name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N" kg="1" m="1" s="-2">
      <Display name="kN" factor="0.001"/>
    </Unit>
    <Unit name="N.m" kg="1" m="2" s="-2"/>
    <Unit name="J" kg="1" m="2" s="-2"/>
    <Unit name="kg" kg="1"/>
    <Unit name="kg.m2" kg="1" m="2"/>
    <Unit name="N/m" kg="1" s="-2">
      <Display name="N/um" factor="1e-6"/>
    </Unit>
    <Unit name="N.s/m" kg="1" s="-1"/>
    <Unit name="s" s="1">
      <Display name="ms" factor="1000"/>
      <Display name="h" factor="2.777777777777778e-4"/>
    </Unit>
    <Unit name="Pa" kg="1" m="-1" s="-2">
      <Display name="MPa" factor="1e-6"/>
      <Display name="GPa" factor="1e-9"/>
    </Unit>
    <Unit name="N/m2" kg="1" m="-1" s="-2">
      <Display name="N/mm2" factor="1e-6"/>
      <Display name="N/(mm.um)" factor="1e-9"/>
    </Unit>
    <Unit name="kg/m3" kg="1" m="-3"/>
    <Unit name="N.m/rad" kg="1" m="2" s="-2" rad="-1"/>
    <Unit name="N.m.s/rad" kg="1" m="2" s="-1" rad="-1"/>
    <Unit name="rad.m/s" rad="1" m="1" s="-1">
      <Display name="rpm.mm" factor="9549.296585513721"/>
    </Unit>
    <Unit name="1"/>
    <Unit name="1/s" s="-1"/>
    <Unit name="m/s2" m="1" s="-2"/>
    <Unit name="m/s3" m="1" s="-3"/>
    <Unit name="A" A="1"/>
    <Unit name="V" kg="1" m="2" s="-3" A="-1"/>
    <Unit name="Ohm" kg="1" m="2" s="-3" A="-2"/>
    <Unit name="H" kg="1" m="2" s="-2" A="-2">
      <Display name="mH" factor="1000"/>
    </Unit>
    <Unit name="Wb" kg="1" m="2" s="-2" A="-1"/>
    <Unit name="W" kg="1" m="2" s="-3">
      <Display name="kW" factor="0.001"/>
    </Unit>
    <Unit name="N.m/A" kg="1" m="2" s="-2" A="-1"/>
  </UnitDefinitions>

  <Group name="Drive" doc="Drive port: the driven member (screw of the standard and two-stage PRSM, nut of the inverted PRSM). Positive angles and speeds advance the translating member in +x.">
    <Var name="torqueDriven" type="Boolean" causality="parameter" variability="fixed" start="false"
         description="Drive causality (structural). false: speed-driven, input drive.speedCommand, output drive.torque. true: torque-driven, input drive.torqueCommand, outputs drive.angle and drive.speed, drive.inertia is integrated"/>
    <Var name="inertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="0" start="2e-4"
         description="Rotational inertia of the driven member and everything rigidly coupled to it (used when torque-driven; must then be positive)"/>
    <Var name="speedCommand" type="Real" unit="rad/s" displayUnit="rpm" causality="input" variability="continuous" start="0 rpm"
         description="Drive angular velocity command (speed-driven), multiplied by ramp.factor"/>
    <Var name="torqueCommand" type="Real" unit="N.m" causality="input" variability="continuous" start="0"
         description="Motor torque on the driven member (torque-driven), multiplied by ramp.factor"/>
    <Var name="angle" type="Real" unit="rad" displayUnit="deg" causality="output" variability="continuous"
         description="Drive angle of the driven member relative to its start"
         inputs="" initial=""/>
    <Var name="speed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         description="Drive angular velocity of the driven member"
         inputs="speedCommand" initial="torqueDriven /ramp.duration"/>
    <Var name="torque" type="Real" unit="N.m" causality="output" variability="continuous"
         description="Torque the mechanism takes at the drive: the reaction torque a motor must supply when speed-driven"
         inputs="speedCommand" initial="torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"/>
  </Group>

  <Group name="Load" doc="Load port: the translating member and the payload that moves with it.">
    <Var name="mass" type="Real" unit="kg" causality="parameter" variability="fixed" min="1e-3" start="5"
         description="Mass of the translating member plus payload (must be positive)"/>
    <Var name="force" type="Real" unit="N" displayUnit="kN" causality="input" variability="continuous" start="0"
         description="External axial force on the translating member, positive in +x (a load that resists forward travel is negative), multiplied by ramp.factor"/>
    <Var name="position" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Axial position of the translating member"
         inputs="" initial="force /ramp.duration /stroke.startPosition @Stage @Roller @Dynamics @Material"/>
    <Var name="velocity" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous" description="Axial velocity of the translating member"
         inputs="" initial="/drive.speedCommand /drive.torqueDriven /ramp.duration @Stage @Roller @Dynamics"/>
  </Group>

  <Group name="Ramp" doc="Smooth start: drive command and load are multiplied by a C1 ramp (3s^2 - 2s^3, s = t/duration) from zero to one.">
    <Var name="duration" type="Real" unit="s" causality="parameter" variability="fixed" min="0" start="0.1"
         description="Ramp duration from the start time; 0 disables the ramp. The default covers the first drive revolution at the baseline speed (a ramp of duration T at speed w turns w T / 2)"/>
    <Var name="factor" type="Real" unit="1" causality="output" variability="continuous" description="Current ramp factor, 0 to 1"
         inputs="" initial="duration"/>
  </Group>

  <Group name="Solver" doc="Integrators, apart from the equations: adaptive Dormand-Prince 5(4) with error control (default), classical Runge-Kutta 4 in equal substeps (fixed cost per step; it warns when its step is beyond its stability limit), adaptive implicit L-stable ESDIRK methods of orders 2 to 4 that keep their Jacobian across steps (TR-BDF2 at relativeTolerance 1e-3 runs the roller level faster than the default, within about 0.01 um), or the fixed-step implicit TR-BDF2 (the lumped model's real-time profile: one 1 ms substep per communication step). All land exactly on every communication point. Every fmi2DoStep ends in bounded time: when the integrator cannot go on (a non-finite state, a step below minStepSize, more than 50 rejections in a row, maxStepsPerCommunicationStep steps or maxWallTimePerCommunicationStep seconds in one step) it returns fmi2Discard, keeps the last accepted state (fmi2LastSuccessfulTime) and stays usable for fmi2GetReal, fmi2SetFMUstate, fmi2Reset and fmi2Terminate.">
    <Var name="method" type="Integer" causality="parameter" variability="fixed" min="0" max="5" start="0"
         description="0: adaptive Dormand-Prince 5(4), error-controlled; 1: fixed-step Runge-Kutta 4, substeps of at most fixedStep; 2: adaptive implicit TR-BDF2 (order 2); 3: adaptive implicit ESDIRK3(2)4L[2]SA (order 3); 4: adaptive implicit ESDIRK4(3)6L[2]SA (order 4); 5: fixed-step implicit TR-BDF2, substeps of at most fixedStep with two Newton iterations per stage (real-time profile). The implicit methods are L-stable and keep their Jacobian across steps"/>
    <Var name="relativeTolerance" type="Real" unit="1" causality="parameter" variability="fixed" min="1e-12" max="0.1" start="1e-6"
         description="Relative tolerance of the adaptive integrator (absolute: this times each state's scale: 1 rad, 1 rad/s, 1 um, 1 mm/s, 1 J); a tolerance given to fmi2SetupExperiment replaces it"/>
    <Var name="maxStep" type="Real" unit="s" causality="parameter" variability="fixed" min="1e-9" start="1e-3"
         description="Largest step of the adaptive integrator"/>
    <Var name="fixedStep" type="Real" unit="s" causality="parameter" variability="fixed" min="1e-9" start="2e-5"
         description="Largest substep of the fixed-step methods (solver.method 1 and 5): each communication step is split into equal substeps no longer than this. The default suits RK4 on the lumped model (dynamics.model = 0). RK4 refuses, at fmi2ExitInitializationMode, a step beyond its stability limit (h |lambda| above 2.6) at the start or at the full load, naming the largest stable step (at roller level a few microseconds), and estimates its fastest mode again at every communication step, logging a warning once when the step is beyond the limit there. The fixed-step implicit method (5) has no such limit: one substep of 1e-3 s per communication step holds the lumped model's transmission error within 0.03 um of a tight run"/>
    <Var name="minStepSize" type="Real" unit="s" causality="parameter" variability="tunable" min="0" max="1e-3" start="1e-11"
         description="Floor of the adaptive integrators' step size at relativeTolerance 1e-6 and above, proportionally lower at tighter tolerances (must stay below maxStep): when the step the control proposes falls below it (or below 1e-15 t, where t + h rounds to t), fmi2DoStep returns fmi2Discard with a message naming the cause, time, step size, load, speed and contact pressure. Default 1e-11 s: the default experiments and 150 kN overloads still run with 1e-8 s; the steps across a contact kink shrink with the tolerance (below 1e-11 s at 1e-10), hence the scaling; 0 leaves only the relative floor"/>
    <Var name="maxStepsPerCommunicationStep" type="Integer" causality="parameter" variability="tunable" min="1" start="500000"
         description="Work limit of one fmi2DoStep, independent of the machine: integrator steps, accepted plus rejected (fixed-step profile: substeps, refused before stepping); reaching it returns fmi2Discard with the counts. Default 500000: a default experiment in a single communication step takes at most 72000"/>
    <Var name="maxWallTimePerCommunicationStep" type="Real" unit="s" causality="parameter" variability="tunable" min="0" start="20"
         description="Wall-clock limit of one fmi2DoStep, read every 64 integrator steps; passing it returns fmi2Discard. The only limit that depends on the machine, for configurations whose steps are costly (every roller, TR-BDF2), where maxStepsPerCommunicationStep alone could take minutes; 0: no limit. Default 20 s: a default experiment in a single communication step takes at most 4 s"/>
    <Var name="stepCount" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Internal integration steps taken (accepted) since initialization"/>
    <Var name="rejectedSteps" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Steps the adaptive integrator rejected since initialization"/>
    <Var name="rhsEvaluations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Evaluations of the equations of motion since initialization"/>
    <Var name="stepSize" type="Real" unit="s" causality="output" variability="discrete" inputs="" initial="method fixedStep"
         description="Current step size of the integrator (the adaptive one's proposal)"/>
    <Var name="jacobianEvaluations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Jacobian evaluations of the implicit methods since initialization (finite differences: one evaluation of the equations per state each, counted in rhsEvaluations); 0 for the explicit methods"/>
    <Var name="factorizations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="LU factorizations of the implicit methods' iteration matrix since initialization; 0 for the explicit methods"/>
    <Var name="equilibriumSolves" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Quasi-static roller level (dynamics.model 3 and 4): solves of the rollers' equilibrium since initialization, one per evaluation of the equations (counted in rhsEvaluations) and per output evaluation; 0 for the other models"/>
    <Var name="equilibriumIterations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Quasi-static roller level: Newton iterations of the equilibrium solves since initialization, each one evaluation of every contact (so that the contacts were evaluated equilibriumIterations plus the Jacobians' evaluations times); 0 for the other models"/>
    <Var name="equilibriumJacobians" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Quasi-static roller level: Jacobians of the equilibrium formed since initialization (by differences, 7 evaluations of one roller's contacts per roller, one of a stage's per compliant member); 0 for the other models"/>
    <Var name="quasiStaticLevel" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Quasi-static roller level (dynamics.model 3 and 4): what holds the rollers at this communication point: 0 the dynamic equations of model 1 (2), below the switching load or the friction law's dynamic velocity or back-driven; 1 the level, the flanks' sliding sides at the creep law's steady state; 2 the level, the sliding sides sticking (their creep anchored, below 8 dynamic velocities); 0 for the other models"/>
  </Group>

  <Group name="Transmission" doc="Transmission error of the translating member.">
    <Var name="rigidPosition" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Rigid-body position of the translating member from the drive angle (kinematic formula of the mechanism)"
         inputs="" initial=""/>
    <Var name="transmissionErrorMin" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Smallest transmission error over every accepted integrator step after the ramp, independent of the output interval (0 before the ramp ends)"/>
    <Var name="transmissionErrorMax" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Largest transmission error over every accepted integrator step after the ramp, independent of the output interval (0 before the ramp ends)"/>
    <Var name="transmissionErrorPeakToPeak" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="transmissionErrorMax - transmissionErrorMin (seed 001 Tables 5 and 6). With a load it includes the load-induced change of lead over the window's travel (transmissionErrorDrift), so it grows with the window: compare transmissionErrorDynamicPeakToPeak across speeds, windows and with papers' bands"/>
    <Var name="transmissionErrorDrift" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Drift of the transmission error over the window: the slope of its least-squares straight line over the travel (rigidPosition, every accepted integrator step after the ramp, weighted by travel) times the window's travel. With perfect geometry it is the load-induced change of lead, about -F L / (E A) over the travel L (see the documentation, Drift and dynamic TE)"/>
    <Var name="transmissionErrorPer300mm" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="The least-squares line's slope times 300 mm: the change of lead per 300 mm of travel at the run's load (load-induced, plus any cumulative lead deviation; ISO 3408-3 states its lead deviations per 300 mm)"/>
    <Var name="transmissionErrorDynamicPeakToPeak" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Dynamic transmission error: peak to peak of the transmission error minus its least-squares line over the travel (transmissionErrorDrift taken out), over every accepted integrator step after the ramp; independent of the window's length at constant speed"/>
    <Var name="transmissionErrorDynamicRms" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="RMS of the transmission error minus its least-squares line over the travel (weighted by travel, over the window after the ramp)"/>
    <Var name="transmissionErrorMean" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Time average (trapezoidal, over every accepted integrator step) of the transmission error after the ramp"/>
    <Var name="transmissionErrorDriveOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at order 1, once per drive revolution, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Transmission error spectrum)"/>
    <Var name="transmissionErrorOrbitOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at the rollers' orbit order, orbitOrder, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Transmission error spectrum)"/>
    <Var name="transmissionErrorRollerPassOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at the roller-pass order, rollerPassOrder, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Transmission error spectrum)"/>
    <Var name="transmissionErrorSpinOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at the roller-spin (thread-engagement) order, spinOrder, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Transmission error spectrum)"/>
    <Var name="transmissionErrorMeshOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at the gear-mesh order, meshOrder, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Transmission error spectrum)"/>
    <Var name="transmissionErrorEngagementOrder" type="Real" unit="m" displayUnit="um" causality="output" variability="discrete"
         inputs="" initial="" description="Amplitude of the transmission error at the stage's thread-engagement order, engagementOrder, over the drive angle after the ramp from every accepted integrator step, the mean taken out (0 before the ramp ends; see the documentation, Discrete thread engagement)"/>
    <Var name="orbitOrder" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="Rollers' orbit per drive revolution, omega_c / omega (first stage)"/>
    <Var name="rollerPassOrder" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="Rollers passing a point of the driven member per drive revolution, n |1 - omega_c / omega| (first stage)"/>
    <Var name="spinOrder" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="Roller revolutions relative to the cage per drive revolution: one thread ridge of the single-start roller passes each contact per revolution (first stage)"/>
    <Var name="meshOrder" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="Gear tooth meshes per drive revolution, z_mating |g - omega_c / omega|, g = 1 when the gear member turns with the drive, 0 when fixed (first stage)"/>
    <Var name="actuatorStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Stage @Roller @Dynamics @Material"
         description="Tangent axial stiffness of the whole actuator between drive support and load at the current position: the stages' stageStiffness in series"/>
    <Var name="engagementOrder" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="The stage's thread-engagement order: spinOrder times min(n / gcd(n, n_s), n / gcd(n, n_n)) (n rollers, n_s and n_n starts), where the sum of the rollers' engagement fluctuations first survives; the phase-group count for the defaults (first stage; see the documentation, Discrete thread engagement)"/>
    <Var name="transmissionError" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous" description="Transmission error: load.position minus rigidPosition (seed 001: simulated minus theoretical position)"
         inputs="" initial="/load.force /ramp.duration /stroke.startPosition @Stage @Roller @Dynamics @Material"/>
  </Group>

  <Group name="Energy" doc="Energy account since initialization, integrated with the states: driveWork + loadWork = dissipated + (stored - stored at start).">
    <Var name="driveWork" type="Real" unit="J" causality="output" variability="continuous"
         description="Work done by the drive on the mechanism"
         inputs="" initial=""/>
    <Var name="loadWork" type="Real" unit="J" causality="output" variability="continuous"
         description="Work done by the external axial force on the translating member"
         inputs="" initial=""/>
    <Var name="dissipated" type="Real" unit="J" causality="output" variability="continuous"
         description="Energy dissipated: contact dampers, friction (thread creep, journals, washers), gear mesh damping and the end stops' damping"
         inputs="" initial=""/>
    <Var name="efficiency" type="Real" unit="1" causality="output" variability="discrete"
         inputs="" initial=""
         description="Mean efficiency over the window after the ramp: load work out over drive work in (forward drive; 0 before the ramp ends or without drive work)"/>
    <Var name="forwardEfficiency" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/load.force" initial="/load.force @Stage @Roller @Dynamics @Material"
         description="Closed-form efficiency driving forward at the current load, from the flank contact kinematics and the thread friction law (see the documentation, Efficiency); the lumped model's lossy-gear efficiency"/>
    <Var name="backDrivenEfficiency" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/load.force" initial="/load.force @Stage @Roller @Dynamics @Material"
         description="Closed-form efficiency back-driven (the load driving the drive) at the current load; zero or negative means self-locking"/>
    <Var name="stored" type="Real" unit="J" causality="output" variability="continuous"
         description="Kinetic energy of the masses (and of drive.inertia when torque-driven) plus elastic energy of the compliances and of the end stops"
         inputs="" initial="/load.force /ramp.duration /drive.speedCommand /drive.torqueDriven /drive.inertia /load.mass /stroke.startPosition @Stage @Roller @Dynamics @Material"/>
  </Group>

  <Group name="Dynamics" doc="Roller-level dynamics (seeds 000, 001/002): which model runs, and the contact and friction laws of seed 001/002 Table 2 used by the journal-cage and cage-washer contacts (penalty law) and by all friction (velocity-dependent coefficient).">
    <Var name="model" type="Integer" causality="parameter" variability="fixed" min="0" max="4" start="1"
         description="0: lumped stage springs (the elastic thread force-deflection curve of each stage, no roller states: the cheapest, for hardware in the loop); 1: roller level with one representative roller per stage standing for all (default; exact when the rollers are identical and the mating gear's teeth are a multiple of the roller count, as in every default design); 2: roller level with every roller (needed when the rollers mesh out of phase; about 8 times the cost); 3: quasi-static roller level (experimental), the rollers of model 1 massless and held in equilibrium at every evaluation, the dynamic equations of model 1 until the ramped load reaches 1 % of the static capacity and the flanks slide at the friction law's dynamic velocity (integrated, call by call, with DOPRI5 or ESDIRK4, whichever has cost fewer evaluations), the flanks' sliding sides sticking (their creep anchored) below 8 dynamic velocities, with solver.method 0 only (see the documentation, Quasi-static roller level); 4: the same for every roller (of model 2)"/>
    <Var name="contactStiffness" type="Real" unit="N/m2" displayUnit="N/mm2" causality="parameter" variability="fixed" min="0"
         start="1e5 N/mm2" description="Penalty stiffness k of f = k d^m1 + c d' |d'|^m2 d^m3 (seed 001 Table 2: 100,000 with m1 = 2, read as N/mm^2)"/>
    <Var name="contactDamping" type="Real" unit="1" causality="parameter" variability="fixed" min="0"
         start="10" description="Penalty damping c of the seed 001 law (Table 2: 10, in SI units of the law with its exponents)"/>
    <Var name="stiffnessExponent" type="Real" unit="1" causality="parameter" variability="fixed" min="1" max="3"
         start="2" description="Exponent m1 of the penetration in the elastic term (seed 001 Table 2)"/>
    <Var name="dampingExponent" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="3"
         start="1" description="Exponent m2 of the penetration rate in the damping term (seed 001 Table 2)"/>
    <Var name="penetrationExponent" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="3"
         start="2" description="Exponent m3 of the penetration in the damping term (seed 001 Table 2)"/>
    <Var name="staticFriction" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="1"
         start="0.15" description="Static friction coefficient mu_s (seed 001 Table 2)"/>
    <Var name="dynamicFriction" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="1"
         start="0.10" description="Dynamic friction coefficient mu_d (seed 001 Table 2)"/>
    <Var name="staticVelocity" type="Real" unit="m/s" displayUnit="mm/s" causality="parameter" variability="fixed" min="1e-9"
         start="1 mm/s" description="Static threshold velocity v_s (seed 001 Table 2)"/>
    <Var name="dynamicVelocity" type="Real" unit="m/s" displayUnit="mm/s" causality="parameter" variability="fixed" min="1e-9"
         start="1.5 mm/s" description="Dynamic threshold velocity v_d, above which mu = mu_d (seed 001 Table 2); must exceed staticVelocity"/>
    <Var name="creepLength" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="1e-7"
         start="10 um" description="Presliding length s0 of the thread contacts' friction: below sliding they act as a tangential spring of stiffness N / s0 (LuGre form with seed 001's mu(v) as the sliding limit). At least 0.1 um: the stiffness grows as 1 / s0 and the adaptive steps shrink with it (the inverted default experiment's first 0.1 s took 3 s at 10 um, 12 s at 0.1 um, 92 s at 0.01 um)"/>
    <Var name="rollingLength" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-6"
         start="0.5 mm" description="Rolling length over which a thread contact's creep relaxes (about the Hertz contact width at the rated load): a rolling contact renews its surface, so its friction follows the creepage slip / rolling speed (Kalker) instead of sticking"/>
    <Var name="creepDamping" type="Real" unit="s" causality="parameter" variability="fixed" min="0"
         start="1e-6" description="Damping time of the thread contacts' tangential creep spring"/>
    <Var name="meshTransition" type="Real" unit="1" causality="parameter" variability="fixed" min="1e-3" max="0.2"
         start="0.05" description="Width of the single/double tooth-pair stiffness transitions, in mesh periods (a smooth square wave, so the mesh force is the gradient of its energy)"/>
  </Group>
  <Group name="Stage" doc="One roller screw stage: thread and gear geometry, lumped axial compliance, and the per-stage outputs.">
    <Var name="screwPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-3"
         start="25 mm" description="Screw thread pitch diameter d_s"/>
    <Var name="rollerPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-3"
         start="10 mm" description="Roller thread pitch diameter d_r"/>
    <Var name="nutPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed" description="Nut thread pitch diameter d_n = d_s + 2 d_r (assembly condition)"
         inputs="" initial="screwPitchDiameter rollerPitchDiameter"/>
    <Var name="pitch" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-4"
         start="2.5 mm" description="Thread pitch P, common to screw, rollers and nut"/>
    <Var name="screwStarts" type="Integer" causality="parameter" variability="fixed" min="1" start="5"
         description="Number of screw thread starts n_s"/>
    <Var name="rollerStarts" type="Integer" causality="parameter" variability="fixed" min="1" max="1" start="1"
         description="Number of roller thread starts n_r (1 for all PRSM designs)"/>
    <Var name="nutStarts" type="Integer" causality="parameter" variability="fixed" min="1" start="5"
         description="Number of nut thread starts n_n"/>
    <Var name="flankAngle" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed" min="0.05" max="1.45"
         start="45 deg" description="Thread flank angle beta, from the radial plane (45 deg for the 90 deg PRSM profile)"/>
    <Var name="rollerCount" type="Integer" causality="parameter" variability="fixed" min="1" max="40" start="9"
         description="Number of rollers (see the documentation for how the default follows from the fit and assembly conditions)"/>
    <Var name="gearModule" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-5"
         start="0.5 mm" description="Module of the synchronizing gears"/>
    <Var name="rollerGearTeeth" type="Integer" causality="parameter" variability="fixed" min="1" start="20"
         description="Teeth of each roller gear"/>
    <Var name="matingGearTeeth" type="Integer" causality="parameter" variability="fixed" min="1" start="90"
         description="Teeth of the gear the roller gears mesh with"/>
    <Var name="lead" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed" description="Lead: travel of the translating member per revolution of the driven member"
         inputs="" initial="pitch screwStarts"/>
    <Var name="axialDamping" type="Real" unit="N.s/m" causality="parameter" variability="tunable" min="0"
         start="1e4" description="Axial damping of the stage's thread contacts, parallel to their elastic force"/>
    <Var name="engagedThreads" type="Integer" causality="parameter" variability="fixed" min="1" max="80" start="12"
         description="Engaged threads per roller and side (roller thread length / pitch)"/>
    <Var name="dedendumRatio" type="Real" unit="1" causality="parameter" variability="fixed" min="0.05" max="0.45" start="0.23"
         description="Tooth height from root to pitch line over the pitch, h_f / P (seed 003 Table 1: 0.20 to 0.24); the teeth are loaded at the pitch line where they are P/2 thick"/>
    <Var name="addendumRatio" type="Real" unit="1" causality="parameter" variability="fixed" min="0.01" max="0.45" start="0.23"
         description="Crest height over the pitch line over the pitch, h_a / P, the smallest of screw, rollers and nut (default: the dedendum's 0.23, symmetric teeth); only the ratings' truncated-contact check uses it: the contact ellipse at the basic static rating must end before the crest, h_a / cos(flankAngle) along the flank from the pitch point (rating.truncationLoad)"/>
    <Var name="nutOuterDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-3"
         start="60 mm" description="Outer diameter of the nut body (radial dilation of the nut teeth, nut axial compliance)"/>
    <Var name="screwBore" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="0 mm" description="Bore of a hollow screw (0: solid)"/>
    <Var name="screwLength" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-3"
         start="500 mm" description="Length of the screw: its threaded length (the stroke of a standard PRSM), its length as a column (buckling) and its span as a rotating shaft (whirling speed)"/>
    <Var name="nutLength" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="60 mm" description="Length of the nut. Standard PRSM: the nut with its rollers travels along the screw, stroke screwLength - nutLength. Inverted PRSM: the nut's threaded length, along which the rollers (engagedThreads pitch + 2 gearFaceWidth long) travel with the screw, stroke nutLength - roller length"/>
    <Var name="sameSideLoading" type="Boolean" causality="parameter" variability="fixed" start="true"
         description="true: the screw's load and the nut's support act at the same end of the engagement (screw and nut bodies loaded in opposite senses, the uneven case); false: at opposite ends"/>
    <Var name="threadRelief" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0 um" description="Thread modification: extra axial clearance of the first nut-side thread at the loaded end, tapering linearly to zero over threadReliefThreads"/>
    <Var name="threadReliefThreads" type="Integer" causality="parameter" variability="fixed" min="0" max="80" start="0"
         description="Threads over which threadRelief tapers to zero (0: no relief)"/>
    <Var name="pitchError" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="-1e-4" max="1e-4"
         start="0 um" description="Lead error of the nut thread relative to the roller per thread: thread i gets (i - 1) pitchError more clearance (shifted so the tightest thread has none)"/>
    <Var name="nutThreadModification" array="80" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="-1e-4" max="1e-4"
         start="0 um" description="Extra axial clearance of this nut-side thread contact (profile modification or measured pitch deviation), from the nut's supported end; added to threadRelief and pitchError"/>
    <Var name="screwThreadModification" array="80" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="-1e-4" max="1e-4"
         start="0 um" description="Extra axial clearance of this screw-side thread contact, from the nut's supported end"/>
    <Var name="threadClearance" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0 um" description="Axial play of each roller thread contact between its two flanks (roller level; 0: both flanks just touch unloaded, as the elastic thread curves assume; see the documentation, Elastic threads)"/>
    <Var name="gearFaceWidth" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-5"
         start="3 mm" description="Face width of each synchronizing gear (one at each roller end)"/>
    <Var name="gearPressureAngle" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed" min="0.17" max="0.61"
         start="20 deg" description="Pressure angle of the synchronizing gears"/>
    <Var name="gearBacklash" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="20 um" description="Total backlash of each roller gear mesh on the line of action"/>
    <Var name="gearToothStiffness" type="Real" unit="N/m2" displayUnit="N/(mm.um)" causality="parameter" variability="fixed" min="0"
         start="14 N/(mm.um)" description="Single tooth-pair mesh stiffness per face width (ISO 6336-1 typical c' = 14 N/(mm um)); the mesh stiffness alternates between one and two pairs as the contact ratio sets"/>
    <Var name="gearDamping" type="Real" unit="N.s/m" causality="parameter" variability="fixed" min="0"
         start="40" description="Damping of each gear mesh on the line of action while the teeth are in contact"/>
    <Var name="gearImpactVelocity" type="Real" unit="m/s" displayUnit="mm/s" causality="parameter" variability="fixed" min="0" max="10"
         start="0 mm/s" description="Seed 000's meshing impact: relative velocity v_m of a tooth pair entering mesh (from the deviation of the actual from the theoretical tooth path); each engagement adds a half-sine pulse of peak F_max = v_m sqrt(b c' I_roller) / r_b,roller (seed 000 with a non-turning mating gear) on the loaded flank. 0: off (seed 000 gives no value). A fixed velocity for perfect gears (gearAccuracyGrade 0); with a grade the velocity follows from the grade (gearImpactVelocityPerMeshRate) and this must be 0"/>
    <Var name="gearImpactDuration" type="Real" unit="s" displayUnit="ms" causality="parameter" variability="fixed" min="1e-7"
         start="1e-4" description="Duration t_m of seed 000's meshing-impact pulse"/>
    <Var name="gearAccuracyGrade" type="Integer" causality="parameter" variability="fixed" min="0" max="12"
         start="0" description="ISO 1328-1:1995 flank tolerance grade of the roller gears and the mating gear: 0 perfect gears (gearImpactVelocity as set); 1 to 12 (m 0.5 to 70 mm, d 5 to 10000 mm) give each gear the grade's single pitch deviation f_pt and total profile deviation F_alpha, which excite the mesh (profile: a mesh-periodic transmission error of peak to peak F_alpha,roller + F_alpha,mating; pitch: alternating tooth places +-f_pt / 2) and set seed 000's meshing-impact velocity from the early engagement they cause (gearImpactVelocity must then be 0; see the documentation, Gear accuracy)"/>
    <Var name="rollerGearSinglePitchDeviation" type="Real" unit="m" displayUnit="um" causality="calculatedParameter" variability="fixed"
         inputs="" initial="gearAccuracyGrade gearModule rollerGearTeeth"
         description="Single pitch deviation f_pt of the roller gears at gearAccuracyGrade (ISO 1328-1:1995, reference diameter gearModule rollerGearTeeth; 0 for grade 0)"/>
    <Var name="matingGearSinglePitchDeviation" type="Real" unit="m" displayUnit="um" causality="calculatedParameter" variability="fixed"
         inputs="" initial="gearAccuracyGrade gearModule matingGearTeeth"
         description="Single pitch deviation f_pt of the mating gear (screw gear or ring gear) at gearAccuracyGrade (ISO 1328-1:1995; 0 for grade 0)"/>
    <Var name="rollerGearProfileDeviation" type="Real" unit="m" displayUnit="um" causality="calculatedParameter" variability="fixed"
         inputs="" initial="gearAccuracyGrade gearModule rollerGearTeeth"
         description="Total profile deviation F_alpha of the roller gears at gearAccuracyGrade (ISO 1328-1:1995; 0 for grade 0)"/>
    <Var name="matingGearProfileDeviation" type="Real" unit="m" displayUnit="um" causality="calculatedParameter" variability="fixed"
         inputs="" initial="gearAccuracyGrade gearModule matingGearTeeth"
         description="Total profile deviation F_alpha of the mating gear at gearAccuracyGrade (ISO 1328-1:1995; 0 for grade 0)"/>
    <Var name="gearImpactVelocityPerMeshRate" type="Real" unit="m" displayUnit="um" causality="calculatedParameter" variability="fixed"
         inputs="" initial="gearAccuracyGrade gearModule rollerGearTeeth matingGearTeeth gearPressureAngle"
         description="Seed 000's meshing-impact velocity v_m per tooth mesh per second (m/s per 1/s) at gearAccuracyGrade: the normal relative velocity of the flanks where a pair engages early, ahead of the line of action, because the next flank leads by (f_pt,roller + f_pt,mating) cos(alpha); v_m = this times the current mesh rate (0 for grade 0: then gearImpactVelocity applies)"/>
    <Var name="journalDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-5"
         start="5 mm" description="Diameter of the roller journals running in the cage holes"/>
    <Var name="journalClearance" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="5 um" description="Radial clearance of a journal in its cage hole (seeds give none; an H7/g6 fit on a 5 mm journal gives 2 to 12 um)"/>
    <Var name="washerClearance" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-2"
         start="50 um" description="Axial clearance of the cage between the washers (spacers) on the member the rollers travel with, each side"/>
    <Var name="cageMass" type="Real" unit="kg" causality="parameter" variability="fixed" min="1e-6"
         start="0.03" description="Mass of the cage (carrier) of this stage (must be positive)"/>
    <Var name="cageInertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="1e-12"
         start="7e-6" description="Rotational inertia of the cage about the screw axis (must be positive)"/>
    <Var name="rollerMass" type="Real" unit="kg" causality="calculatedParameter" variability="fixed"
         inputs="" initial="rollerPitchDiameter pitch engagedThreads gearFaceWidth journalDiameter /material.density"
         description="Mass of one roller: a steel cylinder of the pitch diameter over the threads and both gears, plus two journals one diameter long"/>
    <Var name="gearNaturalFrequency" type="Real" unit="rad/s" displayUnit="rpm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="rollerPitchDiameter pitch engagedThreads gearFaceWidth journalDiameter gearModule rollerGearTeeth matingGearTeeth gearPressureAngle gearToothStiffness /material.density"
         description="Seed 000's characteristic frequency of the roller gear mesh, omega = sqrt(k_m (1/m_q + 1/m_n)): k_m the mean mesh stiffness (gearToothStiffness gearFaceWidth times the contact ratio), m_q = I_r / r_b^2 the roller's polar inertia on the roller gear's base circle, 1/m_n = 0 for the mating gear, whose member does not turn against the rollers' drive. Seed 000's frequency ratio is omega_e = drive speed / this; the mesh frequency over it is the gear pair's Omega"/>
    <Var name="maxLoad" type="Real" unit="N" displayUnit="kN" causality="parameter" variability="fixed" min="1"
         start="60 kN" description="Largest stage load of the precomputed force-deflection curve; beyond it the curve is extended with its last tangent stiffness (a warning is logged)"/>
    <Var name="leadAccuracyClass" type="Integer" causality="parameter" variability="fixed" min="0" max="10"
         start="0" description="ISO 3408-3 tolerance class of screw and nut threads: 0 uses the lead-error parameters below as set (default: perfect threads); 1, 3, 5 (positioning classes P1, P3, P5) or 7, 9, 10 (transport classes T7, T9, T10) set both members to the class's worst case: a cumulative deviation of v_300p per 300 mm and, for P classes, a once-per-revolution deviation of peak to peak v_2pi p (see the documentation, Lead errors)"/>
    <Var name="screwLeadDeviation" type="Real" unit="1" causality="parameter" variability="fixed" min="-1e-3" max="1e-3"
         start="0" description="Cumulative lead deviation of the screw thread: axial error per axial length (ISO 3408-3's travel deviation over 300 mm divided by 300 mm; 0: perfect). Enters the thread approach of every roller at its contact (see the documentation, Lead errors)"/>
    <Var name="screwLeadErrorAmplitude" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0" description="Amplitude of the periodic lead deviation of the screw thread within one revolution, a sin(order chi + phase) of the material angle chi (half of ISO 3408-3's travel variation within one revolution, v_2pi; 0: perfect)"/>
    <Var name="screwLeadErrorOrder" type="Integer" causality="parameter" variability="fixed" min="1" max="1000"
         start="1" description="Harmonic order of the periodic lead deviation of the screw thread per revolution"/>
    <Var name="screwLeadErrorPhase" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed"
         start="0" description="Phase of the periodic lead deviation of the screw thread"/>
    <Var name="nutLeadDeviation" type="Real" unit="1" causality="parameter" variability="fixed" min="-1e-3" max="1e-3"
         start="0" description="Cumulative lead deviation of the nut thread: axial error per axial length (ISO 3408-3's travel deviation over 300 mm divided by 300 mm; 0: perfect). Enters the thread approach of every roller at its contact (see the documentation, Lead errors)"/>
    <Var name="nutLeadErrorAmplitude" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0" description="Amplitude of the periodic lead deviation of the nut thread within one revolution, a sin(order chi + phase) of the material angle chi (half of ISO 3408-3's travel variation within one revolution, v_2pi; 0: perfect)"/>
    <Var name="nutLeadErrorOrder" type="Integer" causality="parameter" variability="fixed" min="1" max="1000"
         start="1" description="Harmonic order of the periodic lead deviation of the nut thread per revolution"/>
    <Var name="nutLeadErrorPhase" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed"
         start="0" description="Phase of the periodic lead deviation of the nut thread"/>
    <Var name="screwRunout" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0" description="Radial run-out of the screw thread as the eccentricity e of its pitch cylinder from the screw's rotation axis: half the total indicated run-out (TIR = 2 e, the value ISO 3408-3 and catalogues tabulate). The thread surface at material angle chi lies e cos(chi - screwRunoutPhase) further out; it enters every roller's screw-side thread approach through the flank angle (see the documentation, Manufacturing errors; 0: runs true)"/>
    <Var name="screwRunoutPhase" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed" min="-1e3" max="1e3"
         start="0" description="Material angle of the screw thread's largest radius (the direction of the eccentricity)"/>
    <Var name="nutRunout" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="0" max="1e-3"
         start="0" description="Radial run-out of the nut thread as the eccentricity e of its pitch cylinder from the nut's rotation axis (TIR / 2): the nut's thread surface at material angle chi lies e cos(chi - nutRunoutPhase) further out, away from the roller (see the documentation, Manufacturing errors; 0: runs true)"/>
    <Var name="nutRunoutPhase" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed" min="-1e3" max="1e3"
         start="0" description="Material angle of the nut thread's largest radius (the direction of the eccentricity)"/>
    <Var name="loadSharingFactor" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Largest roller thread load over the mean roller thread load (1: equal sharing). Every roller simulated: from the rollers' axial thread forces; lumped model: each roller's load at the stage deflection with its errors; representative roller: the quasi-static solve of the rollers in parallel at the stage's thread force (see the documentation, Manufacturing errors)"/>
    <Var name="memberCompliance" type="Boolean" causality="parameter" variability="fixed" start="true"
         description="true: the long member between its support and the thread engagement (standard PRSM: the screw shaft on its thrust bearing; inverted PRSM: the nut body on its bearing; two-stage stage 2: the secondary screw on the thrust bearing in the primary nut) is an axial spring E A / L, L the free length that changes with the stroke (see the documentation, Member compliance); false: rigid, as the thread model alone"/>
    <Var name="memberSupportPosition" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="-10" max="10"
         start="-30 mm" description="Where the long member is supported axially, in the stroke coordinate (stroke.startPosition's: 0 at the backward end of the stroke): the stroke position at which the engagement's end facing the support would reach it, so that the free length is |position - memberSupportPosition|. Must lie at least one pitch outside the stroke (0 to the stage's stroke). Two-stage: in each stage's own stroke, the stages starting at the same fraction of their strokes"/>
    <Var name="memberFreeLength" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Stage @Roller @Dynamics @Material"
         description="Free length L of the long member from its support to the engagement at the current position (0 with memberCompliance false)"/>
    <Var name="memberStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Stage @Roller @Dynamics @Material"
         description="Axial stiffness E A / L of the long member between support and engagement at the current position (A: screw root section less the bore, or the nut body between its root and outer diameters; 0 with memberCompliance false, meaning rigid)"/>
    <Var name="memberDeflection" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Stage @Roller @Dynamics @Material"
         description="Axial deflection of the long member between support and engagement, positive when it lets the translating member lag (a resisting load), in every mechanism and model: lumped, its compliance times the thread force; roller level, the displacement of the member's engagement region on its spring (see the documentation, Member compliance)"/>
    <Var name="stageStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Stage @Roller @Dynamics @Material"
         description="Tangent axial stiffness of the stage at the current position and load: axialStiffness (threads) in series with memberStiffness"/>
    <Var name="discreteEngagement" type="Boolean" causality="parameter" variability="fixed" start="true"
         description="true: each roller side's thread stiffness follows the number of ridges engaged at the current thread phase, N_eff / N_mean, as ridges enter and leave the roller's threaded length over its end chamfers (roller level and lumped model); false: constant (see the documentation, Discrete thread engagement)"/>
    <Var name="rollerThreadLength" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0" max="1"
         start="0 mm" description="Threaded length L of a roller in contact, the engagement window (0: engagedThreads pitch, the roller thread length engagedThreads stands for). The engaged ridge count is constant when L - threadChamfer is a whole number of pitches"/>
    <Var name="threadChamfer" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-6" max="0.05"
         start="0.75 mm" description="Length c of the chamfer (relief) at each end of the roller thread over which a ridge's contact ramps in (raised cosine); at most half of rollerThreadLength"/>
    <Var name="maxPhaseGroups" type="Integer" causality="parameter" variability="fixed" min="1" max="40"
         start="4" description="Most representative rollers dynamics.model = 1 simulates in this stage: one per phase group when phaseGroups is at most this, else one roller whose stiffness is the exact mean of every roller's engagement"/>
    <Var name="phaseGroups" type="Integer" causality="calculatedParameter" variability="fixed"
         inputs="" initial="rollerCount screwStarts nutStarts matingGearTeeth"
         description="Phase groups of the rollers: rollers with the same screw helix, nut helix and gear mesh phase, rollerCount / gcd(rollerCount, screwStarts, nutStarts, matingGearTeeth); dynamics.model = 1 simulates one roller per group"/>
    <Var name="meanEngagedRidges" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="discreteEngagement rollerThreadLength threadChamfer pitch engagedThreads"
         description="Mean engaged ridge count per roller side, (rollerThreadLength - threadChamfer) / pitch"/>
    <Var name="engagementFluctuation" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="discreteEngagement rollerThreadLength threadChamfer pitch engagedThreads"
         description="Peak to peak of a roller side's stiffness factor N_eff / N_mean over one thread phase (0: constant)"/>
    <Var name="axialStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Tangent axial stiffness of the stage's threads (all rollers, teeth, Hertz contacts and bodies) at the current thread load"/>
    <Var name="axialSecantStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Secant axial stiffness of the stage's threads at the current thread load: |F| over the deflection of the force-deflection curve at F (from no load; the tangent axialStiffness at zero load), the figure catalogues quote at a reference load; below the tangent one, the Hertz contacts stiffening with load"/>
    <Var name="nutThreadShare" array="80" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Share of a roller's load carried by this nut-side thread, counted from the nut's supported end"/>
    <Var name="screwThreadShare" array="80" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Share of a roller's load carried by this screw-side thread, counted from the nut's supported end"/>
    <Var name="maxContactPressure" type="Real" unit="Pa" displayUnit="MPa" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Largest Hertz peak pressure over all thread contacts of the stage"/>
    <Var name="rootStress" type="Real" unit="Pa" displayUnit="MPa" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Largest tooth-root bending stress 6 W c / a^2 over screw, roller and nut teeth (smeared ring load W: a lower bound near a point contact)"/>
    <Var name="coreStress" type="Real" unit="Pa" displayUnit="MPa" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Axial stress of the screw core, 4 F / (pi (d_s^2 - bore^2)) with the pitch diameter (seed 003)"/>
    <Var name="equivalentStress" type="Real" unit="Pa" displayUnit="MPa" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="Von Mises stress of the screw core at the root diameter from axial force and the stage's torque, sqrt(sigma^2 + 3 tau^2) (see the documentation, Strength and buckling)"/>
    <Var name="strengthSafetyFactor" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"
         description="material.yieldStrength / equivalentStress (large at no load)"/>
    <Var name="rollerOrbitSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         description="Roller orbit (revolution) speed about the screw axis: roller level, the mean over the simulated rollers of their orbit speed (a state); lumped model, the rigid kinematics at the current drive speed"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration screwPitchDiameter rollerPitchDiameter"/>
    <Var name="rollerSpinSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         description="Roller spin speed about its own axis relative to the carrier frame (the seeds' convention: positive for forward drive): roller level, the mean over the simulated rollers; lumped model, the rigid kinematics"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration screwPitchDiameter rollerPitchDiameter"/>
    <Var name="threadAxialForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         description="Axial force transmitted by the threads of this stage (compliance force), positive pushing the translating member in +x"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"/>
    <Var name="threadContactForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         description="Mean normal thread contact force per roller and side: lumped model, |threadAxialForce| / (rollerCount cos(beta) cos(lambda)) (equal load sharing); roller level, the mean of screwContactForce and nutContactForce"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material"/>
    <Var name="screwContactForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal thread contact force between one roller and the screw, mean over the rollers (seed 001 F_rs)"/>
    <Var name="nutContactForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal thread contact force between one roller and the nut, mean over the rollers (seed 001 F_rn)"/>
    <Var name="screwFrictionForce" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force in the thread contact between one roller and the screw (magnitude in the tangent plane), mean over the rollers (roller level)"/>
    <Var name="nutFrictionForce" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force in the thread contact between one roller and the nut (magnitude in the tangent plane), mean over the rollers (roller level)"/>
    <Var name="screwBackFlankForce" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal force on the less loaded flank of the screw-side thread contact, per roller, mean over the rollers (roller level; 0 with the lumped model). The loaded flanks of the two sides are parallel, so friction lying in a loaded flank is carried by a back flank (see the documentation, Thread contact kinematics)"/>
    <Var name="screwFrictionRadial" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the screw-side thread contact on one roller, radial component, outward from the screw axis, mean over the rollers (roller level)"/>
    <Var name="screwFrictionTangential" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the screw-side thread contact on one roller, tangential component, in the sense of the orbit, mean over the rollers (roller level)"/>
    <Var name="screwFrictionAxial" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the screw-side thread contact on one roller, axial component, in +x, mean over the rollers (roller level)"/>
    <Var name="screwSpinMoment" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Spin (pivoting) friction moment about the normal of the screw-side thread contact, per roller, mean over the rollers (roller level): mu N a phi_M(kappa), Coulomb friction over the Hertz patch that slides and spins"/>
    <Var name="screwSlidingSpeed" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Sliding speed of a roller against the screw at the flanks&apos; contact point, in the tangent plane, mean over the rollers (roller level)"/>
    <Var name="nutBackFlankForce" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal force on the less loaded flank of the nut-side thread contact, per roller, mean over the rollers (roller level; 0 with the lumped model). The loaded flanks of the two sides are parallel, so friction lying in a loaded flank is carried by a back flank (see the documentation, Thread contact kinematics)"/>
    <Var name="nutFrictionRadial" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the nut-side thread contact on one roller, radial component, outward from the screw axis, mean over the rollers (roller level)"/>
    <Var name="nutFrictionTangential" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the nut-side thread contact on one roller, tangential component, in the sense of the orbit, mean over the rollers (roller level)"/>
    <Var name="nutFrictionAxial" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Friction force of the nut-side thread contact on one roller, axial component, in +x, mean over the rollers (roller level)"/>
    <Var name="nutSpinMoment" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Spin (pivoting) friction moment about the normal of the nut-side thread contact, per roller, mean over the rollers (roller level): mu N a phi_M(kappa), Coulomb friction over the Hertz patch that slides and spins"/>
    <Var name="nutSlidingSpeed" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Sliding speed of a roller against the nut at the flanks&apos; contact point, in the tangent plane, mean over the rollers (roller level)"/>
    <Var name="screwContactOffset" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="screwPitchDiameter rollerPitchDiameter pitch screwStarts nutStarts flankAngle"
         description="Distance of the screw-side flank contact point from the line of centres, tangentially (rigid geometry of the two helicoidal flanks: 0 where the helices are parallel; Jones and Velinsky 2013)"/>
    <Var name="nutContactOffset" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="screwPitchDiameter rollerPitchDiameter pitch screwStarts nutStarts flankAngle"
         description="Distance of the nut-side flank contact point from the line of centres, tangentially (rigid geometry of the two helicoidal flanks: 0 where the helices are parallel; Jones and Velinsky 2013)"/>
    <Var name="gearForceLeft" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Tooth force of the gear mesh at the left roller end (towards -x) on the line of action, mean over the rollers; the sign tells the flank (positive: the flank that drives the roller forward)"/>
    <Var name="gearForceRight" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Tooth force of the gear mesh at the right roller end (towards +x), mean over the rollers, signed as gearForceLeft"/>
    <Var name="gearTransmissionErrorLeft" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Dynamic transmission error of the gear mesh at the left roller end (seed 000): the relative displacement of the teeth on the line of action over the half backlash the centre distance leaves, delta / b, so that the flanks close at +-1 (positive past +1 where gearForceLeft is positive). Not a mean: the first roller's (the representative roller with dynamics.model 1; see roller[#].gearTransmissionErrorLeft for the others). 0 with the lumped model, with gearBacklash 0 or where the centre distance has closed the backlash (see the documentation, Synchronizing gears)"/>
    <Var name="gearTransmissionErrorRight" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Dynamic transmission error of the gear mesh at the right roller end over the half backlash, as gearTransmissionErrorLeft (the first roller's, not a mean)"/>
    <Var name="gearTransmissionErrorRateLeft" type="Real" unit="1/s" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Rate of gearTransmissionErrorLeft, d(delta / b)/dt (the first roller's, not a mean; 0 where gearTransmissionErrorLeft is 0 by definition)"/>
    <Var name="gearTransmissionErrorRateRight" type="Real" unit="1/s" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Rate of gearTransmissionErrorRight, d(delta / b)/dt (the first roller's, not a mean)"/>
    <Var name="gearMeshPhase" type="Real" unit="rad" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Mesh phase of the first roller's gear meshes (not a mean; both roller ends share it), in [0, 2 pi): 2 pi times the fractional part of rollerGearTeeth times the roller's spin angle relative to the line of centres over 2 pi (plus the roller's offset), the phase of the mesh-stiffness variation, advancing for forward drive: it wraps once per tooth mesh, where Poincare sections are taken (0 with the lumped model)"/>
    <Var name="gearMeshImpactVelocity" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Material @Roller @Dynamics"
         description="Seed 000's meshing-impact velocity v_m in use: with gearAccuracyGrade, gearImpactVelocityPerMeshRate times the current mesh rate rollerGearTeeth |rollerSpinSpeed| / 2 pi; with grade 0, gearImpactVelocity (0 in the lumped model, which has no gears)"/>
    <Var name="journalForceLeft" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Contact force between the left journal (towards -x) and its cage hole, mean over the rollers"/>
    <Var name="journalForceRight" type="Real" unit="N" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Contact force between the right journal (towards +x) and its cage hole, mean over the rollers"/>
    <Var name="cageSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Angular velocity of the cage (carrier); the rigid model's roller orbit speed"/>
    <Var name="deflection" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous" description="Axial deflection of the stage's threads (lumped: the stage compliance less memberDeflection; roller level: screw-side plus nut-side thread approach, mean over the rollers)"
         inputs="" initial="/load.force /ramp.duration @Stage @Roller @Dynamics @Material"/>
  </Group>

  <Group name="Roller" doc="Per-roller manufacturing errors (parameters, all models) and per-roller outputs of the roller-level model (dynamics.model = 2; with a representative roller every roller reports its values; 0 with the lumped model, except loadShare). Rollers are numbered from the cage's zero angle in the sense of the drive.">
    <Var name="roller[#].screwContactForce" array="40" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal thread contact force between this roller and the screw"/>
    <Var name="roller[#].nutContactForce" array="40" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Normal thread contact force between this roller and the nut"/>
    <Var name="roller[#].pitchDiameterDeviation" array="40" type="Real" unit="m" displayUnit="um" causality="parameter" variability="fixed" min="-1e-4" max="1e-4"
         start="0" description="Deviation of this roller's pitch diameter from rollerPitchDiameter (positive: larger): its flanks stand Delta d / 2 further into both the screw and the nut, an axial interference Delta d / 2 tan(beta) per side (see the documentation, Manufacturing errors). Rollers beyond rollerCount must stay 0"/>
    <Var name="roller[#].pitchDeviation" array="40" type="Real" unit="1" causality="parameter" variability="fixed" min="-1e-3" max="1e-3"
         start="0" description="Cumulative pitch deviation of this roller's thread: axial error per axial length, the flank at station xi from the roller centre lying xi times this off (see the documentation, Manufacturing errors). Rollers beyond rollerCount must stay 0"/>
    <Var name="roller[#].loadShare" array="40" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="This roller's thread load over the mean roller thread load (1 with equal sharing; as loadSharingFactor)"/>
    <Var name="roller[#].orbitSpeed" array="40" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Orbit (revolution) speed of this roller about the screw axis"/>
    <Var name="roller[#].spinSpeed" array="40" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Spin speed of this roller relative to the carrier frame (the seeds' sign convention: positive for forward drive)"/>
    <Var name="roller[#].gearTransmissionErrorLeft" array="40" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Dynamic transmission error of this roller's left gear mesh over the half backlash, as the stage's gearTransmissionErrorLeft (flanks at +-1)"/>
    <Var name="roller[#].gearTransmissionErrorRight" array="40" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Material @Dynamics"
         description="Dynamic transmission error of this roller's right gear mesh over the half backlash, as the stage's gearTransmissionErrorRight (flanks at +-1)"/>
  </Group>
  <Group name="Material" doc="Material of screw, rollers and nut (one steel for all).">
    <Var name="density" type="Real" unit="kg/m3" causality="parameter" variability="fixed" min="1000" max="30000"
         start="7850" description="Density (roller masses and inertias)"/>
    <Var name="youngsModulus" type="Real" unit="Pa" displayUnit="GPa" causality="parameter" variability="fixed" min="1e9"
         start="212e9" description="Young's modulus E"/>
    <Var name="poissonRatio" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="0.49"
         start="0.29" description="Poisson's ratio nu"/>
    <Var name="yieldStrength" type="Real" unit="Pa" displayUnit="MPa" causality="parameter" variability="fixed" min="1e6"
         start="930e6" description="Yield strength (42CrMo4 quenched and tempered), the short-column critical stress sigma_l of seed 003"/>
    <Var name="bucklingA" type="Real" unit="Pa" displayUnit="MPa" causality="parameter" variability="fixed" min="0"
         start="980.7e6" description="Intermediate-column constant a of sigma_c = a - b lambda (Cr-Mo steel, handbook value; see the documentation, References)"/>
    <Var name="bucklingB" type="Real" unit="Pa" displayUnit="MPa" causality="parameter" variability="fixed" min="0"
         start="5.296e6" description="Intermediate-column constant b of sigma_c = a - b lambda (Cr-Mo steel, handbook value; see the documentation, References)"/>
    <Var name="proportionalSlenderness" type="Real" unit="1" causality="parameter" variability="fixed" min="1"
         start="55" description="Slenderness lambda_p above which Euler's formula applies (Cr-Mo steel, handbook value; see the documentation, References)"/>
    <Var name="allowablePressure" type="Real" unit="Pa" displayUnit="MPa" causality="parameter" variability="fixed" min="1e6"
         start="4200 MPa" description="Allowable Hertz peak pressure of the thread contacts: the static load capacity rating.staticLoad is the load at which the most heavily loaded contact reaches it (ISO 76: 4200 MPa for point contact of through-hardened bearing steel)"/>
    <Var name="pressureLimit" type="Real" unit="Pa" displayUnit="MPa" causality="parameter" variability="fixed" min="1e6"
         start="8400 MPa" description="Hertz peak pressure on the flanks past which the elastic contact law no longer describes them (twice the allowable 4200 MPa: the flanks deform plastically well beyond ISO 76's permanent-deformation limit). An fmi2DoStep that starts with a stage's maxContactPressure above it returns fmi2Discard with a message naming the load and the pressure, and the FMU stays where it is; overload below it simply runs (with the static-capacity warning)"/>
  </Group>

  <Group name="Stroke" doc="Stroke of the translating member and its end stops: a penalty contact against the fixed frame at each end (spring and damper, never pulling), whose energy enters the energy account; a warning is logged when a stop is reached.">
    <Var name="length" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage" description="Usable stroke between the two end stops, from the threaded lengths (standard PRSM: screwLength - nutLength; inverted: nutLength - roller length; two-stage: the sum of both stages')"/>
    <Var name="startPosition" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="100 mm" description="Position of the translating member at the start, measured from the backward (-x) end of the stroke (0 to stroke.length); load.position counts from here"/>
    <Var name="stopStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="parameter" variability="fixed" min="0"
         start="1000 N/um" description="Stiffness k of each end stop (F = max(0, k delta + c w delta'), delta the penetration, w = min(1, delta / 1 um) fades the damper in; 0: no stop force)"/>
    <Var name="stopDamping" type="Real" unit="N.s/m" causality="parameter" variability="fixed" min="0"
         start="2e5" description="Damping c of each end stop while in contact (the default: about critical for the 5 kg member on the default stiffness, stable with the real-time profile's 20 us substep)"/>
    <Var name="remainingForward" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous"
         inputs="" initial="@Stroke /load.force /ramp.duration @Stage @Roller @Dynamics @Material"
         description="Stroke left before the forward (+x) end stop: its position minus load.position (negative: pressed into the stop)"/>
    <Var name="remainingBackward" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous"
         inputs="" initial="@Stroke /load.force /ramp.duration @Stage @Roller @Dynamics @Material"
         description="Stroke left before the backward (-x) end stop: load.position minus its position (negative: pressed into the stop)"/>
    <Var name="stopForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="" initial="@Stroke /load.force /ramp.duration @Stage @Roller @Dynamics @Material"
         description="Force of the end stops on the translating member, positive in +x (0 between the stops)"/>
  </Group>

  <Group name="Speed" doc="Speed limits of the screw: its first critical (whirling) speed as a rotating beam on its supports, the permissible speed (0.8 of it, catalogue practice, for a screw that turns) and the speed factor n d_0 against an assumed limit; a warning is logged when the drive speed passes the permissible speed or the speed-factor limit.">
    <Var name="supportFactor" type="Real" unit="1" causality="parameter" variability="fixed" min="0.1" max="100"
         start="9.8696" description="(beta_1 L)^2 of the screw's first bending mode for its supports (Blevins Table 8-1): fixed-free 3.516, simply supported (pinned-pinned) 9.870, fixed-simply supported 15.418, fixed-fixed 22.373"/>
    <Var name="speedFactorLimit" type="Real" unit="rad.m/s" displayUnit="rpm.mm" causality="parameter" variability="fixed" min="1e-6"
         start="150000 rpm.mm" description="Largest speed factor n d_0 (drive speed in rpm times screw pitch diameter in mm). Our assumption, of the order roller screw catalogues quote, not a standard's value: see the documentation"/>
    <Var name="criticalSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="supportFactor @Stage @Material"
         description="First critical (whirling) speed of the screw, omega_1 = (beta_1 L)^2 sqrt(E I / (rho A L^4)) with the root-diameter section (and bore) and L = screwLength (two-stage: the lower of both screws)"/>
    <Var name="permissibleSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="supportFactor speedFactorLimit @Stage @Material"
         description="Largest drive speed the envelope permits: 0.8 criticalSpeed for a screw that turns (catalogue practice, e.g. HIWIN's n_p = 0.8 n_k, n_k = 2.71e8 f_n d_r / l^2 rpm) and speedFactorLimit / d_0, the lower; the inverted PRSM's screw does not turn, so there the speed factor alone governs (two-stage: the lower of both stages)"/>
    <Var name="speedFactor" type="Real" unit="rad.m/s" displayUnit="rpm.mm" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration @Stage"
         description="Speed factor n d_0: |drive.speed| times the screw pitch diameter (two-stage: the larger)"/>
  </Group>

  <Group name="Rating" doc="Load ratings and life: the basic dynamic load rating from Lundberg-Palmgren's stress criterion at the flanks' own curvatures (the stage read as a thrust bearing whose rolling elements are the rollers), the basic static load rating by the standards' convention (ISO 76, ISO 3408-5: ideal geometry, equal shares, 4200 MPa), the static capacity under the model's own load distribution, the truncated-contact check, and the basic rating life at the run's cubic mean load.">
    <Var name="staticLoad" type="Real" unit="N" displayUnit="kN" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage @Material"
         description="Static load capacity under the model's own load distribution (not the standards' basic static rating, which is basicStaticLoad): the axial load at which the Hertz peak pressure of the most heavily loaded thread contact (the elastic model's shares) reaches material.allowablePressure (two-stage: the lower stage); a warning is logged when the thread load exceeds it"/>
    <Var name="basicStaticLoad" type="Real" unit="N" displayUnit="kN" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage @Material"
         description="Basic static axial load rating C_0a by the standards' convention (ISO 76 thrust bearings, ISO 3408-5 ball screws): ideal geometry, every contact of every engaged thread equally loaded, the Hertz peak pressure at material.allowablePressure (4200 MPa) at the flanks' own curvatures, the lower of screw and nut side (two-stage: the lower stage). The figure to compare with a catalogue's C0a; not valid where rating.truncated"/>
    <Var name="dynamicLoad" type="Real" unit="N" displayUnit="kN" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage @Material"
         description="Basic dynamic axial load rating C_a: the load for a rating life of 10^6 drive revolutions at 90 % reliability, from Lundberg-Palmgren's stress criterion (c = 31/3, h = 7/3, e = 10/9) evaluated at the principal curvatures of each flank contact, with the elastic model's load distribution over the threads (see the documentation, Load ratings; two-stage: both stages in series)"/>
    <Var name="truncationLoad" type="Real" unit="N" displayUnit="kN" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage @Material"
         description="Axial load (the standards' equal shares) at which a thread contact's ellipse reaches a crest: its semi-axis along the flank equals addendumRatio pitch / cos(flankAngle), the distance from the pitch point to the nearest crest (the lowest over sides and stages)"/>
    <Var name="truncated" type="Boolean" causality="calculatedParameter" variability="fixed"
         inputs="" initial="@Stage @Material"
         description="true: truncationLoad is below basicStaticLoad, the contact ellipse at the rated load runs past a crest (ISO 76 excludes truncated contacts), so the ratings are not valid as standard ratings; a warning is logged at initialization"/>
    <Var name="meanLoad" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="" initial=""
         description="Cubic mean axial load over the drive revolutions since the start, F_m = (int |F|^3 dn / int dn)^(1/3), F the external load plus the end stops' reaction, from every accepted integrator step (0 before the drive turns)"/>
    <Var name="life" type="Real" unit="1" causality="output" variability="continuous"
         inputs="" initial=""
         description="Basic rating life L10 = (dynamicLoad / meanLoad)^3 10^6 drive revolutions (capped at 1e20); catalogues warn that it overstates the life of short strokes (loaded stroke under about 1.5 nut lengths)"/>
    <Var name="lifeTime" type="Real" unit="s" displayUnit="h" causality="output" variability="continuous"
         inputs="" initial=""
         description="The rating life as running time at the run's mean drive speed (revolutions turned over the time since the start; capped at 1e20 s)"/>
  </Group>

  <Group name="Strength" doc="Column buckling of the screw (seed 003): slenderness, critical stress over the short, intermediate and long ranges, critical load; the two-stage assembly as a stepped column.">
    <Var name="endFactor" type="Real" unit="1" causality="parameter" variability="fixed" min="0.1" max="4"
         start="1" description="Effective length factor mu_1 of the column's end conditions: pinned-pinned 1, fixed-free 2, fixed-pinned 0.7, fixed-fixed 0.5"/>
    <Var name="requiredSafetyFactor" type="Real" unit="1" causality="parameter" variability="tunable" min="1"
         start="1.5" description="Safety factor K below which a warning is logged (seed 003: [sigma] = sigma_max / K)"/>
    <Var name="slenderness" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         initial="endFactor @Stage @Roller @Dynamics @Material" description="Slenderness lambda = mu_1 mu_2 L / i of the column (i of the thinnest section, at its root diameter)"/>
    <Var name="lengthFactorRatio" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         initial="endFactor @Stage @Roller @Dynamics @Material" description="Coefficient mu_2 of the variable cross-section in F_c = pi^2 E I_1 / (mu_1 mu_2 L)^2 (seed 003; 1 for a uniform screw)"/>
    <Var name="criticalLoad" type="Real" unit="N" displayUnit="kN" causality="calculatedParameter" variability="fixed"
         initial="endFactor @Stage @Roller @Dynamics @Material" description="Critical axial load of the column: sigma_c A over the short, intermediate and long ranges (seed 003)"/>
    <Var name="bucklingSafetyFactor" type="Real" unit="1" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force endFactor @Stage @Roller @Dynamics @Material"
         description="criticalLoad over the current thread axial force (the load treated as compressive)"/>
  </Group>

  <Group name="Intermediate" doc="Two-stage PRSM: primary nut, sleeve, thrust bearing and secondary hollow screw, translating together.">
    <Var name="mass" type="Real" unit="kg" causality="parameter" variability="fixed" min="1e-3" start="150"
         description="Mass of the primary nut, sleeve and secondary hollow screw (must be positive)"/>
    <Var name="secondaryScrewMass" type="Real" unit="kg" causality="parameter" variability="fixed" min="1e-4"
         start="120" description="Part of intermediate.mass that is the secondary hollow screw, which the compliant thrust bearing separates from the primary nut and sleeve (roller level; must be smaller than intermediate.mass)"/>
    <Var name="secondaryScrewInertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="1e-9"
         start="0.48" description="Rotational inertia of the secondary hollow screw about its axis (roller level, compliant hexagon)"/>
    <Var name="bearingStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="parameter" variability="fixed" min="0"
         start="2000 N/um" description="Axial stiffness of the thrust bearing through which the primary nut pushes the secondary screw (roller level; 0 with hexagonStiffness 0: rigid couplings; seed 003 gives no value)"/>
    <Var name="bearingDamping" type="Real" unit="N.s/m" causality="parameter" variability="fixed" min="0"
         start="2.2e4" description="Axial damping of the thrust bearing"/>
    <Var name="hexagonStiffness" type="Real" unit="N.m/rad" causality="parameter" variability="fixed" min="0"
         start="5e5" description="Torsional stiffness between the primary screw's hexagonal end and the secondary screw (roller level; about G J / L of the hollow screw; 0 with bearingStiffness 0: rigid couplings)"/>
    <Var name="hexagonDamping" type="Real" unit="N.m.s/rad" causality="parameter" variability="fixed" min="0"
         start="40" description="Torsional damping of the hexagonal coupling"/>
    <Var name="position" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Axial position of the primary nut (and of the secondary hollow screw)"
         inputs="" initial="/load.force /ramp.duration /stroke.startPosition @Stage @Roller @Dynamics @Material"/>
    <Var name="bearingForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material @Intermediate"
         description="Force of the thrust bearing on the secondary screw, positive pushing it in +x (roller level with the compliant coupling; 0 otherwise)"/>
    <Var name="hexagonTorque" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage @Roller @Dynamics @Material @Intermediate"
         description="Torque the hexagonal profile passes from the primary to the secondary screw (roller level with the compliant coupling; 0 otherwise)"/>
    <Var name="velocity" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous" description="Axial velocity of the primary nut"
         inputs="" initial="/drive.speedCommand /drive.torqueDriven /ramp.duration @Stage @Roller @Dynamics"/>
  </Group>
  <!-- The servo motor's groups (ServoMotor.xml) go here. -->
  <Group name="ServoMotor" doc="Permanent-magnet synchronous servo motor in the rotor dq frame (amplitude-invariant Park transform; Krause, Wasynczuk and Sudhoff): L_d di_d/dt = v_d - R i_d + w_e L_q i_q, L_q di_q/dt = v_q - R i_q - w_e (L_d i_d + psi), w_e = p w_m, T_e = 3/2 p (psi i_q + (L_d - L_q) i_d i_q), with continuous-time PI current loops (pole-zero cancellation, i_d reference 0, q reference from the command limited to currentLimit), decoupling feedforward, the voltage limit |v_dq| &lt;= V_dc / sqrt 3 with d-axis priority and back-calculation anti-windup. Inputs are held over a communication step; outputs are computed from the state and the inputs as currently set.">
    <Var name="commandIsCurrent" type="Boolean" causality="parameter" variability="fixed" start="false"
         description="false: the command is torqueCommand, q-current reference = torqueCommand / torqueConstant; true: the command is currentCommand, the q-current reference itself (both limited to currentLimit)"/>
    <Var name="torqueCommand" type="Real" unit="N.m" causality="input" variability="continuous" start="5"
         description="Torque command (used when commandIsCurrent = false). The start value 5 N m is the default experiment's torque step at t = 0 (3.125 A, within the voltage limit at standstill); a controller connected to it overrides it"/>
    <Var name="currentCommand" type="Real" unit="A" causality="input" variability="continuous" start="0"
         description="q-current command (used when commandIsCurrent = true)"/>
    <Var name="polePairs" type="Integer" causality="parameter" variability="fixed" min="1" max="100" start="4"
         description="Pole pairs p: electrical speed w_e = p w_m"/>
    <Var name="torqueConstant" type="Real" unit="N.m/A" causality="parameter" variability="fixed" min="1e-6" max="1000" start="1.6"
         description="Torque constant K_t = 3/2 p psi (torque per ampere of q current, amplitude-invariant: the phase current amplitude) at i_d = 0"/>
    <Var name="fluxLinkage" type="Real" unit="Wb" causality="calculatedParameter" variability="fixed"
         inputs="" initial="polePairs torqueConstant"
         description="Permanent-magnet flux linkage psi = 2 K_t / (3 p)"/>
    <Var name="resistance" type="Real" unit="Ohm" causality="parameter" variability="fixed" min="1e-4" max="1000" start="0.55"
         description="Phase resistance R (must be positive)"/>
    <Var name="inductanceD" type="Real" unit="H" displayUnit="mH" causality="parameter" variability="fixed" min="1e-7" max="10" start="6e-3"
         description="d-axis inductance L_d (must be positive)"/>
    <Var name="inductanceQ" type="Real" unit="H" displayUnit="mH" causality="parameter" variability="fixed" min="1e-7" max="10" start="6e-3"
         description="q-axis inductance L_q (must be positive; L_q &gt; L_d: an interior-magnet machine with reluctance torque)"/>
    <Var name="currentLimit" type="Real" unit="A" causality="parameter" variability="fixed" min="1e-3" max="1e5" start="35"
         description="Limit of the q-current reference |i_q,ref| (must be positive): the peak torque is torqueConstant x currentLimit (56 N m by default)"/>
    <Var name="dcLinkVoltage" type="Real" unit="V" causality="parameter" variability="fixed" min="1" max="1e5" start="560"
         description="DC-link voltage V_dc of the inverter (must be positive; 560 V: a rectified 400 V three-phase supply)"/>
    <Var name="voltageLimit" type="Real" unit="V" causality="calculatedParameter" variability="fixed"
         inputs="" initial="dcLinkVoltage"
         description="Largest voltage amplitude |v_dq| = V_dc / sqrt 3 (space-vector PWM in its linear range)"/>
    <Var name="ratedSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="parameter" variability="fixed" min="0" max="1e5" start="1200 rpm"
         description="Speed at which ratedSpeedVoltageMargin is evaluated (informational: it changes nothing else)"/>
    <Var name="ratedSpeedVoltageMargin" type="Real" unit="1" causality="calculatedParameter" variability="fixed"
         inputs="" initial="ratedSpeed polePairs torqueConstant resistance inductanceQ currentLimit dcLinkVoltage"
         description="voltageLimit over the steady-state voltage |v_dq| at ratedSpeed with i_q = currentLimit, i_d = 0 (v_d = -w_e L_q i_q, v_q = R i_q + w_e psi): above 1 the current loops can drive the full current at that speed"/>
    <Var name="electromagneticTorque" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="" initial=""
         description="Air-gap torque T_e = 3/2 p (psi i_q + (L_d - L_q) i_d i_q)"/>
    <Var name="current.d" type="Real" unit="A" causality="output" variability="continuous" inputs="" initial=""
         description="d-axis current i_d (amplitude-invariant: phase current amplitude)"/>
    <Var name="current.q" type="Real" unit="A" causality="output" variability="continuous" inputs="" initial=""
         description="q-axis current i_q"/>
    <Var name="current.qReference" type="Real" unit="A" causality="output" variability="continuous"
         inputs="torqueCommand currentCommand" initial="commandIsCurrent torqueConstant currentLimit"
         description="q-current reference after the current limit"/>
    <Var name="voltage.d" type="Real" unit="V" causality="output" variability="continuous"
         inputs="shaft.speed" initial=""
         description="Applied d-axis voltage v_d (after the voltage limit)"/>
    <Var name="voltage.q" type="Real" unit="V" causality="output" variability="continuous"
         inputs="torqueCommand currentCommand shaft.speed"
         initial="commandIsCurrent torqueConstant polePairs currentLimit inductanceQ dcLinkVoltage currentLoop.bandwidth currentLoop.decoupling shaft.torqueOutput"
         description="Applied q-axis voltage v_q (after the voltage limit)"/>
    <Var name="voltageSaturated" type="Integer" causality="output" variability="discrete"
         inputs="torqueCommand currentCommand shaft.speed"
         initial="commandIsCurrent torqueConstant polePairs currentLimit inductanceQ dcLinkVoltage currentLoop.bandwidth currentLoop.decoupling shaft.torqueOutput"
         description="1 while the voltage limit cuts the current controllers' demand (the current cannot follow its reference), 0 otherwise"/>
    <Var name="electricalPower" type="Real" unit="W" displayUnit="kW" causality="output" variability="continuous"
         inputs="torqueCommand currentCommand shaft.speed" initial=""
         description="Electrical input power 3/2 (v_d i_d + v_q i_q)"/>
    <Var name="copperLoss" type="Real" unit="W" causality="output" variability="continuous" inputs="" initial=""
         description="Copper loss 3/2 R (i_d^2 + i_q^2)"/>
    <Var name="frictionLoss" type="Real" unit="W" causality="output" variability="continuous"
         inputs="shaft.speed" initial="friction.viscous friction.coulomb friction.coulombSpeed shaft.torqueOutput"
         description="Friction loss T_f(w_m) w_m, plus the coupling damper's c (w_m - w_in)^2 with the compliant coupling"/>
    <Var name="mechanicalPower" type="Real" unit="W" displayUnit="kW" causality="output" variability="continuous"
         inputs="shaft.speed shaft.angle shaft.loadTorque"
         initial="friction.viscous friction.coulomb friction.coulombSpeed shaft.torqueOutput coupling.stiffness"
         description="Power delivered at the shaft port: shaft.torque times the port's speed (torque output: shaft.speed; speed output: rotor.speed)"/>
  </Group>

  <Group name="ServoShaft" doc="The motor's shaft port and its causality (structural).">
    <Var name="torqueOutput" type="Boolean" causality="parameter" variability="fixed" start="true"
         description="Shaft causality. true: inputs shaft.speed and shaft.angle, output shaft.torque (rigid with coupling.stiffness = 0: the rotor inertia is not integrated, add rotor.inertia to the driven mechanism's inertia; coupling.stiffness &gt; 0: the rotor is integrated and coupled through a spring-damper). false: input shaft.loadTorque, outputs rotor.speed and rotor.angle; rotor.inertia + shaft.loadInertia is integrated"/>
    <Var name="speed" type="Real" unit="rad/s" displayUnit="rpm" causality="input" variability="continuous" start="0"
         description="Speed of the driven shaft (torque output; e.g. the screw's drive.speed), held over a step"/>
    <Var name="angle" type="Real" unit="rad" displayUnit="deg" causality="input" variability="continuous" start="0"
         description="Angle of the driven shaft (torque output; e.g. the screw's drive.angle); within a step it advances with the held shaft.speed. An angle not set again since the last step is taken as so advanced"/>
    <Var name="loadTorque" type="Real" unit="N.m" causality="input" variability="continuous" start="0"
         description="Torque the load takes at the shaft (speed output; e.g. the speed-driven screw's drive.torque), held over a step"/>
    <Var name="loadInertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="0" max="1e3" start="0"
         description="Inertia rigidly on the shaft outside the motor, integrated with the rotor when torqueOutput = false (e.g. the inverted screw's nut, 2e-4, which the speed-driven screw does not integrate)"/>
    <Var name="torque" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="speed angle loadTorque" initial="torqueOutput /coupling.stiffness @ServoFriction"
         description="Torque the motor delivers to the driven shaft: rigid, T_e - T_f(shaft.speed); compliant, k (theta_m - theta_in) + c (w_m - w_in); speed output, shaft.loadTorque (echoed)"/>
  </Group>

  <Group name="ServoRotor" doc="The motor's rotor.">
    <Var name="inertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="0" max="1e3" start="1.2e-3"
         description="Rotor inertia J (integrated with the compliant coupling or the speed output, then it must be positive; with the rigid torque output it is not integrated here)"/>
    <Var name="speed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="/shaft.speed" initial="/shaft.torqueOutput"
         description="Rotor speed w_m: shaft.speed echoed with the rigid torque output; the integrated rotor's otherwise (compliant coupling: starts at shaft.speed; speed output: starts at rest)"/>
    <Var name="angle" type="Real" unit="rad" displayUnit="deg" causality="output" variability="continuous"
         inputs="/shaft.angle /shaft.speed" initial="/shaft.torqueOutput"
         description="Rotor angle: shaft.angle echoed with the rigid torque output (advanced with the held shaft.speed until set again); the integrated rotor's otherwise (compliant: starts at shaft.angle; speed output: at 0)"/>
  </Group>

  <Group name="ServoCoupling" doc="Spring-damper between the rotor and the driven shaft with the torque output (split inertia): coupling.stiffness &gt; 0 integrates the rotor.">
    <Var name="stiffness" type="Real" unit="N.m/rad" causality="parameter" variability="fixed" min="0" max="1e9" start="0"
         description="Torsional stiffness k of the coupling (torque output; 0: rigid, the rotor is not integrated)"/>
    <Var name="damping" type="Real" unit="N.m.s/rad" causality="parameter" variability="fixed" min="0" max="1e6" start="0"
         description="Torsional damping c of the coupling (used with stiffness &gt; 0)"/>
  </Group>

  <Group name="ServoFriction" doc="Bearing friction of the rotor: T_f(w) = b w + T_c w / sqrt(w^2 + w_s^2), a Coulomb term smoothed below the regularization speed w_s.">
    <Var name="viscous" type="Real" unit="N.m.s/rad" causality="parameter" variability="fixed" min="0" max="1e3" start="1e-3"
         description="Viscous friction coefficient b"/>
    <Var name="coulomb" type="Real" unit="N.m" causality="parameter" variability="fixed" min="0" max="1e4" start="0.1"
         description="Coulomb friction torque T_c (reached well above coulombSpeed)"/>
    <Var name="coulombSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="parameter" variability="fixed" min="1e-6" max="1e4" start="0.5"
         description="Regularization speed w_s of the Coulomb term (the friction is T_c / sqrt 2 at w_s, slope T_c / w_s through zero)"/>
  </Group>

  <Group name="ServoCurrentLoop" doc="Continuous-time PI current controllers in the dq frame, designed by pole-zero cancellation (K_p = L w_c, K_i = R w_c: with decoupling the closed loop is w_c / (s + w_c)), with back-calculation anti-windup of tracking time 1 / w_c at the voltage limit.">
    <Var name="bandwidth" type="Real" unit="rad/s" causality="parameter" variability="fixed" min="1" max="1e7" start="6283.185307179586"
         description="Closed-loop bandwidth w_c of the current loops [rad/s] (must be positive; default 2 pi 1000)"/>
    <Var name="decoupling" type="Boolean" causality="parameter" variability="fixed" start="true"
         description="Feedforward of the speed voltages: -w_e L_q i_q on d, w_e (L_d i_d + psi) on q"/>
    <Var name="proportionalGainD" type="Real" unit="Ohm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="bandwidth /inductanceD" description="K_p,d = L_d w_c [V/A]"/>
    <Var name="proportionalGainQ" type="Real" unit="Ohm" causality="calculatedParameter" variability="fixed"
         inputs="" initial="bandwidth /inductanceQ" description="K_p,q = L_q w_c [V/A]"/>
    <Var name="integralTimeD" type="Real" unit="s" causality="calculatedParameter" variability="fixed"
         inputs="" initial="/inductanceD /resistance" description="Integral time T_i,d = K_p,d / K_i = L_d / R (K_i = R w_c)"/>
    <Var name="integralTimeQ" type="Real" unit="s" causality="calculatedParameter" variability="fixed"
         inputs="" initial="/inductanceQ /resistance" description="Integral time T_i,q = K_p,q / K_i = L_q / R"/>
  </Group>

  <Group name="ServoEnergy" doc="Energy integrals since initialization (states of the integration): electrical = copperLoss + frictionLoss + mechanical + (stored - stored at the start), to the integrator's accuracy.">
    <Var name="electrical" type="Real" unit="J" causality="output" variability="continuous" inputs="" initial=""
         description="Electrical energy taken from the inverter, the integral of electricalPower"/>
    <Var name="copperLoss" type="Real" unit="J" causality="output" variability="continuous" inputs="" initial=""
         description="Integral of copperLoss"/>
    <Var name="frictionLoss" type="Real" unit="J" causality="output" variability="continuous" inputs="" initial=""
         description="Integral of frictionLoss (bearing friction and the coupling damper)"/>
    <Var name="mechanical" type="Real" unit="J" causality="output" variability="continuous"
         inputs="/shaft.angle /shaft.speed" initial=""
         description="Work delivered at the shaft port, the integral of mechanicalPower (with the compliant coupling also the work of a new shaft.angle moving the spring's far end)"/>
    <Var name="stored" type="Real" unit="J" causality="output" variability="continuous"
         inputs="/shaft.angle /shaft.speed" initial="/shaft.torqueOutput /coupling.stiffness /rotor.inertia"
         description="Stored energy: magnetic 3/4 (L_d i_d^2 + L_q i_q^2), plus the rotor's kinetic energy (speed output: with shaft.loadInertia) and the coupling spring's when the rotor is integrated"/>
  </Group>

  <Group name="ServoSolver" doc="Integration of the motor: adaptive Dormand-Prince 5(4) with error control, the inputs held, every communication point reached exactly. A call that cannot finish (the work or wall-clock limit, a non-finite state) returns fmi2Discard with the last good state kept.">
    <Var name="relativeTolerance" type="Real" unit="1" causality="parameter" variability="tunable" min="1e-14" max="1e-3" start="1e-8"
         description="Relative tolerance; absolute: the same times 1 A, 1 V, 1 J, 1 rad, 1 rad/s; a tolerance given to fmi2SetupExperiment replaces it"/>
    <Var name="maxStepsPerCommunicationStep" type="Integer" causality="parameter" variability="tunable" min="1" start="1000000"
         description="Work limit of one fmi2DoStep: integrator steps, accepted plus rejected; reaching it returns fmi2Discard"/>
    <Var name="maxWallTimePerCommunicationStep" type="Real" unit="s" causality="parameter" variability="tunable" min="0" start="20"
         description="Wall-clock limit of one fmi2DoStep in seconds (0: none); passing it returns fmi2Discard"/>
    <Var name="steps" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Accepted integration steps since initialization"/>
    <Var name="rejectedSteps" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Rejected integration steps since initialization"/>
    <Var name="rhsEvaluations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Evaluations of the equations since initialization"/>
  </Group>

  <Group name="GearPair" doc="Non-dimensional gear pair with backlash (Kahraman and Singh 1990; the reduced form of seed 000's ring-gear / roller-gear subsystem): x'' + 2 zeta x' + (1 + eps cos phi) f(x) = F_m + F_h Omega^2 cos phi, phi' = Omega, f(x) = x - 1 (x > 1), 0 (|x| &lt;= 1), x + 1 (x &lt; -1). Time is tau = omega_n t (the FMU's time is non-dimensional), x the dynamic transmission error on the line of action in half-backlashes. The excitation parameters are tunable: a master may change them between communication steps (continuation in a bifurcation sweep); the phase is integrated, so it stays continuous when frequencyRatio changes. One forcing period is 2 pi / frequencyRatio; outputs after a communication step of whole forcing periods are the stroboscopic (Poincare) samples.">
    <Var name="dampingRatio" type="Real" unit="1" causality="parameter" variability="tunable" min="0" max="10" start="0.05"
         description="Damping ratio zeta = c_m / (2 m_e omega_n) of the mesh"/>
    <Var name="stiffnessVariation" type="Real" unit="1" causality="parameter" variability="tunable" min="0" max="0.99" start="0.2"
         description="Relative amplitude eps of the mesh-stiffness variation k(tau) = 1 + eps cos phi (below 1: the stiffness stays positive)"/>
    <Var name="meanForce" type="Real" unit="1" causality="parameter" variability="tunable" min="-1e3" max="1e3" start="0.1"
         description="Mean transmitted force F_m = F / (k_m b), b the half backlash"/>
    <Var name="excitationForce" type="Real" unit="1" causality="parameter" variability="tunable" min="-1e3" max="1e3" start="0.1"
         description="Amplitude F_h of the excitation F_h Omega^2 cos phi: a static transmission error e(t) = F_h b cos(omega_mesh t) seen through the inertia, m_e e'' / (k_m b)"/>
    <Var name="frequencyRatio" type="Real" unit="1" causality="parameter" variability="tunable" min="1e-3" max="100" start="1"
         description="Excitation frequency Omega = omega_mesh / omega_n (seed 000's omega_e = omega_s / omega with the excitation at the screw speed)"/>
    <Var name="x0" type="Real" unit="1" causality="parameter" variability="fixed" min="-1e6" max="1e6" start="1.1"
         description="Initial displacement x(tau_start) in half-backlashes"/>
    <Var name="v0" type="Real" unit="1" causality="parameter" variability="fixed" min="-1e6" max="1e6" start="0"
         description="Initial rate x'(tau_start)"/>
    <Var name="phase0" type="Real" unit="rad" causality="parameter" variability="fixed" min="-1e6" max="1e6" start="0"
         description="Excitation phase phi at the start time (so that a run may start anywhere on the forcing cycle, e.g. from another run's state)"/>
    <Var name="x" type="Real" unit="1" causality="output" variability="continuous" inputs="" initial="x0"
         description="Dynamic transmission error x in half-backlashes: above 1 the drive flanks are in contact, below -1 the back flanks"/>
    <Var name="v" type="Real" unit="1" causality="output" variability="continuous" inputs="" initial="v0"
         description="Rate x' = dx/dtau"/>
    <Var name="excitationPhase" type="Real" unit="rad" causality="output" variability="continuous" inputs="" initial="phase0"
         description="Excitation phase phi modulo 2 pi, in [0, 2 pi): Omega tau mod 2 pi for a run from tau = 0 with phase0 = 0 and a constant Omega"/>
    <Var name="meshForce" type="Real" unit="1" causality="output" variability="continuous" inputs="" initial="x0 phase0 stiffnessVariation"
         description="Mesh force (1 + eps cos phi) f(x) in units of k_m b (the elastic tooth force; 0 in the backlash)"/>
    <Var name="contactState" type="Integer" causality="output" variability="discrete" inputs="" initial="x0"
         description="Which flanks touch: 1 the drive flanks (x &gt; 1), 0 none (in the backlash), -1 the back flanks (x &lt; -1)"/>
  </Group>

  <Group name="GearPairSolver" doc="Integration of the gear pair: adaptive Dormand-Prince 5(4) between transitions, each transition through x = +-1 located on the step's continuous extension and restarted there (not smeared), every communication point reached exactly. A call that cannot finish (maxStepsPerCommunicationStep, the wall-clock limit, a non-finite state) returns fmi2Discard with the last good state kept.">
    <Var name="relativeTolerance" type="Real" unit="1" causality="parameter" variability="tunable" min="1e-14" max="1e-3" start="1e-10"
         description="Relative and absolute tolerance of the integrator (the states are of order one); a tolerance given to fmi2SetupExperiment replaces it. The default follows period-doubling cascades: the error over a run falls in proportion to it"/>
    <Var name="maxStepsPerCommunicationStep" type="Integer" causality="parameter" variability="tunable" min="1" start="10000000"
         description="Work limit of one fmi2DoStep: integrator steps, accepted plus rejected, plus located transitions; reaching it returns fmi2Discard"/>
    <Var name="maxWallTimePerCommunicationStep" type="Real" unit="s" causality="parameter" variability="tunable" min="0" start="20"
         description="Wall-clock limit of one fmi2DoStep in seconds (0: none); passing it returns fmi2Discard"/>
    <Var name="steps" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Accepted integration steps since initialization"/>
    <Var name="rejectedSteps" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Rejected integration steps since initialization"/>
    <Var name="rhsEvaluations" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Evaluations of the equations since initialization"/>
    <Var name="events" type="Integer" causality="output" variability="discrete" inputs="" initial=""
         description="Transitions through x = +-1 (contact loss, drive-flank and back-flank impacts) located since initialization"/>
  </Group>

  <!-- The position controller's and the load profile's groups (PositionController.xml, LoadProfile.xml) go here. -->
  <Group name="PositionController" doc="Cascaded position and speed control of a servo axis (Ellis, Control System Design Guide; Schroeder, Elektrische Antriebe - Regelung von Antriebssystemen): a profile generator (none, trapezoidal or jerk-limited double S, Biagiotti and Melchiorri ch. 3) turns the position setpoint into a reference; a proportional position loop with velocity feedforward commands the motor speed (limited); a PI speed loop with acceleration (inertia) feedforward commands the motor torque (limited), its integrator protected by back-calculation anti-windup (Astrom and Hagglund, Advanced PID Control). A setpoint that changes while a move runs is queued: the running move finishes at its target, the move to the newest setpoint starts when it ends. Continuous (samplingPeriod = 0: the integrator runs within each communication step with the inputs held) or sampled (samplingPeriod &gt; 0: samples at startTime + k samplingPeriod, outputs held between samples; a sample at a communication point is taken with the inputs present there). The reference starts at rest at the fed-back position of the initialization.">
    <Var name="positionSetpoint" type="Real" unit="m" displayUnit="mm" causality="input" variability="continuous" start="10 mm"
         description="Target position of the load; a change starts a move from the current reference (queued while a move runs). Ignored when setpoint.moves &gt; 0 (the move list sets the target)"/>
    <Var name="setpoint.moves" type="Integer" causality="parameter" variability="fixed" min="0" max="8" start="0"
         description="Moves of the built-in move list (0 .. 8): 0, the set point is the input positionSetpoint; above 0, it is setpoint.position[k] from setpoint.time[k] on and the input is ignored (a scenario that needs no signal from outside), the axis holding its initial position before setpoint.time[1]. A move starts at its time exactly (the communication step is split there) and is queued like a changed input while a move runs"/>
    <Var name="setpoint.time" array="8" type="Real" unit="s" causality="parameter" variability="fixed" min="-1e9" max="1e9" start="0"
         description="Time of move k (simulation time); the first setpoint.moves times must increase strictly"/>
    <Var name="setpoint.position" array="8" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="-100" max="100" start="0"
         description="Target position of move k"/>
    <Var name="position" type="Real" unit="m" displayUnit="mm" causality="input" variability="continuous" start="0"
         description="Measured load position (linear scale: the screw's load.position), fed back when feedback.positionSource = 1"/>
    <Var name="motorAngle" type="Real" unit="rad" displayUnit="deg" causality="input" variability="continuous" start="0"
         description="Measured motor angle (encoder: the screw's drive.angle), fed back as feedback.positionOffset + motorAngle lead / 2 pi when feedback.positionSource = 0"/>
    <Var name="speed" type="Real" unit="rad/s" displayUnit="rpm" causality="input" variability="continuous" start="0"
         description="Measured motor speed (the screw's drive.speed), the speed loop's feedback"/>
    <Var name="feedback.positionSource" type="Integer" causality="parameter" variability="fixed" min="0" max="1" start="0"
         description="Position feedback: 0 the motor encoder (semi-closed loop, position = feedback.positionOffset + motorAngle lead / 2 pi), 1 the linear scale (the position input)"/>
    <Var name="feedback.positionOffset" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="-100" max="100" start="0"
         description="Load position at motor angle 0 (encoder feedback only), e.g. the screw's stroke.startPosition to work in its absolute positions"/>
    <Var name="lead" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="1e-5" max="10" start="4.5 mm"
         description="Load travel per motor revolution (1:1 drive; the inverted screw's lead); must be positive"/>
    <Var name="profile.type" type="Integer" causality="parameter" variability="fixed" min="0" max="2" start="2"
         description="Profile generator: 0 none (the reference is the setpoint), 1 trapezoidal velocity (acceleration limited), 2 double S (jerk limited, 7 segments)"/>
    <Var name="profile.maxSpeed" type="Real" unit="m/s" displayUnit="mm/s" causality="parameter" variability="fixed" min="1e-6" max="100" start="90 mm/s"
         description="Largest reference speed of a move (default: the inverted screw's rated 1200 rpm x 4.5 mm); must be positive"/>
    <Var name="profile.maxAcceleration" type="Real" unit="m/s2" causality="parameter" variability="fixed" min="1e-6" max="1e5" start="3"
         description="Largest reference acceleration of a move; must be positive"/>
    <Var name="profile.maxJerk" type="Real" unit="m/s3" causality="parameter" variability="fixed" min="1e-6" max="1e8" start="300"
         description="Largest reference jerk of a double-S move (profile.type = 2); must be positive"/>
    <Var name="positionLoop.gain" type="Real" unit="1/s" causality="parameter" variability="fixed" min="1e-6" max="1e5" start="157.07963267948966"
         description="Position loop gain Kv: speed command (load speed) = Kv x tracking error + feedforward; default w_s / 4 with the speed loop's crossover w_s = 2 pi 100 rad/s; must be positive"/>
    <Var name="speedLoop.velocityFeedforward" type="Real" unit="1" causality="parameter" variability="fixed" min="0" max="1" start="1"
         description="Share of the reference velocity fed forward to the speed command (1: full feedforward, no following error at constant speed)"/>
    <Var name="speedLoop.speedLimit" type="Real" unit="rad/s" displayUnit="rpm" causality="parameter" variability="fixed" min="1e-3" max="1e5" start="1440 rpm"
         description="Limit of the motor speed command, symmetric (default 1.2 x the rated 1200 rpm); must be positive"/>
    <Var name="speedLoop.gain" type="Real" unit="N.m.s/rad" causality="parameter" variability="fixed" min="1e-9" max="1e6" start="0.8796459430051421"
         description="Proportional gain Kp of the speed PI: default J w_s with J = 1.4e-3 kg m2 and the crossover w_s = 2 pi 100 rad/s; must be positive"/>
    <Var name="speedLoop.integralTime" type="Real" unit="s" causality="parameter" variability="fixed" min="1e-6" max="1e4" start="6.366197723675814e-3"
         description="Integral time Ti of the speed PI, Kp (1 + 1 / (Ti s)): default 4 / w_s, the PI zero two octaves below the crossover; must be positive"/>
    <Var name="speedLoop.trackingTime" type="Real" unit="s" causality="parameter" variability="fixed" min="1e-6" max="1e4" start="6.366197723675814e-3"
         description="Back-calculation anti-windup time constant Tt: the integrator is driven by (saturated - unsaturated torque) / Tt as well (default Ti); must be positive and, when sampled, at least samplingPeriod"/>
    <Var name="feedforward.inertia" type="Real" unit="kg.m2" causality="parameter" variability="fixed" min="0" max="1e3" start="1.4e-3"
         description="Inertia of the acceleration feedforward: torque += inertia x motor angular acceleration of the reference (default: rotor 1.2e-3 + nut 2e-4 kg m2); 0 switches it off"/>
    <Var name="feedforward.torque" type="Real" unit="N.m" causality="parameter" variability="fixed" min="-1e4" max="1e4" start="0"
         description="Constant torque feedforward (e.g. a known load torque), added before the limit"/>
    <Var name="torqueLimit" type="Real" unit="N.m" causality="parameter" variability="fixed" min="1e-6" max="1e6" start="50"
         description="Limit of the torque command, symmetric; must be positive"/>
    <Var name="samplingPeriod" type="Real" unit="s" displayUnit="ms" causality="parameter" variability="fixed" min="0" max="10" start="0"
         description="0: continuous controller (integrated within each communication step with the inputs held); above 0: sampled at startTime + k samplingPeriod with the outputs held between samples"/>
    <Var name="torqueCommand" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="positionSetpoint position motorAngle speed" initial="position motorAngle speed @PositionController"
         description="Torque command to the motor (limited to torqueLimit); sampled: that of the last sample"/>
    <Var name="trackingError" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous"
         inputs="positionSetpoint position motorAngle" initial="position motorAngle @PositionController"
         description="Position reference minus fed-back position; sampled: at the last sample"/>
    <Var name="speedCommand" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="positionSetpoint position motorAngle" initial="position motorAngle @PositionController"
         description="Motor speed command of the position loop (limited to speedLoop.speedLimit); sampled: at the last sample"/>
    <Var name="speedError" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         inputs="positionSetpoint position motorAngle speed" initial="position motorAngle speed @PositionController"
         description="Speed command minus measured speed; sampled: at the last sample"/>
    <Var name="torqueSaturated" type="Boolean" causality="output" variability="discrete"
         inputs="positionSetpoint position motorAngle speed" initial="position motorAngle speed @PositionController"
         description="true while the unlimited torque command exceeds torqueLimit; sampled: at the last sample"/>
    <Var name="speedLoop.integral" type="Real" unit="N.m" causality="output" variability="continuous"
         inputs="" initial=""
         description="State of the speed PI's integrator (0 at the start); sampled: the value the next sample uses"/>
    <Var name="positionReference" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous"
         inputs="positionSetpoint" initial="position motorAngle @PositionController"
         description="Position reference of the profile generator at the current time"/>
    <Var name="velocityReference" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous"
         inputs="positionSetpoint" initial="position motorAngle @PositionController"
         description="Velocity reference of the profile generator at the current time"/>
    <Var name="accelerationReference" type="Real" unit="m/s2" causality="output" variability="continuous"
         inputs="positionSetpoint" initial="position motorAngle @PositionController"
         description="Acceleration reference of the profile generator at the current time (the trapezoid's jumps: the value after the jump)"/>
    <Var name="profile.moveStartTime" type="Real" unit="s" causality="output" variability="discrete"
         inputs="positionSetpoint" initial="position motorAngle @PositionController"
         description="Start time of the current (or last) move"/>
    <Var name="profile.moveTime" type="Real" unit="s" causality="output" variability="discrete"
         inputs="positionSetpoint" initial="position motorAngle @PositionController"
         description="Duration of the current (or last) move from rest to rest (0 for profile.type = 0 and before the first move); the reference reaches the target exactly at profile.moveStartTime + profile.moveTime"/>
  </Group>

  <Group name="LoadProfile" doc="A force as a function of time: piecewise linear between the points (profile.time[k], profile.force[k]), k = 1 .. points, held at the first force before the first point and at the last force after the last one. Times are simulation times (not relative to the start time).">
    <Var name="points" type="Integer" causality="parameter" variability="fixed" min="1" max="16" start="2"
         description="Number of points of the profile used (1 .. 16): a single point is a constant force"/>
    <Var name="profile.time" array="16" type="Real" unit="s" causality="parameter" variability="fixed" min="-1e9" max="1e9" start="0"
         description="Time of the point; the first points times must increase strictly"/>
    <Var name="profile.force" array="16" type="Real" unit="N" displayUnit="kN" causality="parameter" variability="fixed" min="-1e9" max="1e9" start="0"
         description="Force at the point (positive in +x; a load that resists forward travel is negative)"/>
    <Var name="force" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous" inputs="" initial="@LoadProfile"
         description="Force of the profile at the current time"/>
  </Group>
</Tables>
