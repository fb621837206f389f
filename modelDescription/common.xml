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
    </Unit>
    <Unit name="1"/>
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
         inputs="speedCommand" initial="torqueDriven /ramp.duration /load.force @Stage"/>
  </Group>

  <Group name="Load" doc="Load port: the translating member and the payload that moves with it.">
    <Var name="mass" type="Real" unit="kg" causality="parameter" variability="fixed" min="0" start="5"
         description="Mass of the translating member plus payload (must be positive)"/>
    <Var name="force" type="Real" unit="N" displayUnit="kN" causality="input" variability="continuous" start="0"
         description="External axial force on the translating member, positive in +x (a load that resists forward travel is negative), multiplied by ramp.factor"/>
    <Var name="position" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Axial position of the translating member"
         inputs="" initial="force /ramp.duration @Stage"/>
    <Var name="velocity" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous" description="Axial velocity of the translating member"
         inputs="" initial=""/>
  </Group>

  <Group name="Ramp" doc="Smooth start: drive command and load are multiplied by a C1 ramp (3s^2 - 2s^3, s = t/duration) from zero to one.">
    <Var name="duration" type="Real" unit="s" causality="parameter" variability="fixed" min="0" start="0.1"
         description="Ramp duration from the start time; 0 disables the ramp. The default covers the first drive revolution at the baseline speed (a ramp of duration T at speed w turns w T / 2)"/>
    <Var name="factor" type="Real" unit="1" causality="output" variability="continuous" description="Current ramp factor, 0 to 1"
         inputs="" initial="duration"/>
  </Group>

  <Group name="Solver" doc="Fixed-substep explicit integrator (classical Runge-Kutta 4) that lands exactly on every communication point.">
    <Var name="maxStep" type="Real" unit="s" causality="parameter" variability="fixed" min="1e-9" start="2e-5"
         description="Largest internal step; each communication step is split into equal substeps no longer than this"/>
    <Var name="stepCount" type="Integer" causality="output" variability="discrete"
         description="Internal integration steps taken since initialization"
         inputs="" initial=""/>
  </Group>

  <Group name="Transmission" doc="Transmission error of the translating member.">
    <Var name="rigidPosition" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Rigid-body position of the translating member from the drive angle (kinematic formula of the mechanism)"
         inputs="" initial=""/>
    <Var name="transmissionError" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous" description="Transmission error: load.position minus rigidPosition (seed 001: simulated minus theoretical position)"
         inputs="" initial="/load.force /ramp.duration @Stage"/>
  </Group>

  <Group name="Energy" doc="Energy account since initialization, integrated with the states: driveWork + loadWork = dissipated + (stored - stored at start).">
    <Var name="driveWork" type="Real" unit="J" causality="output" variability="continuous"
         description="Work done by the drive on the mechanism"
         inputs="" initial=""/>
    <Var name="loadWork" type="Real" unit="J" causality="output" variability="continuous"
         description="Work done by the external axial force on the translating member"
         inputs="" initial=""/>
    <Var name="dissipated" type="Real" unit="J" causality="output" variability="continuous"
         description="Energy dissipated in the compliance dampers"
         inputs="" initial=""/>
    <Var name="stored" type="Real" unit="J" causality="output" variability="continuous"
         description="Kinetic energy of the masses (and of drive.inertia when torque-driven) plus elastic energy of the compliances"
         inputs="" initial="/load.force /ramp.duration @Stage"/>
  </Group>

  <Group name="Stage" doc="One roller screw stage: thread and gear geometry, lumped axial compliance, and the per-stage outputs.">
    <Var name="screwPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="25 mm" description="Screw thread pitch diameter d_s"/>
    <Var name="rollerPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="10 mm" description="Roller thread pitch diameter d_r"/>
    <Var name="nutPitchDiameter" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed" description="Nut thread pitch diameter d_n = d_s + 2 d_r (assembly condition)"
         inputs="" initial="screwPitchDiameter rollerPitchDiameter"/>
    <Var name="pitch" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="2.5 mm" description="Thread pitch P, common to screw, rollers and nut"/>
    <Var name="screwStarts" type="Integer" causality="parameter" variability="fixed" min="1" start="5"
         description="Number of screw thread starts n_s"/>
    <Var name="rollerStarts" type="Integer" causality="parameter" variability="fixed" min="1" max="1" start="1"
         description="Number of roller thread starts n_r (1 for all PRSM designs)"/>
    <Var name="nutStarts" type="Integer" causality="parameter" variability="fixed" min="1" start="5"
         description="Number of nut thread starts n_n"/>
    <Var name="flankAngle" type="Real" unit="rad" displayUnit="deg" causality="parameter" variability="fixed" min="0" max="1.5"
         start="45 deg" description="Thread flank angle beta, from the radial plane (45 deg for the 90 deg PRSM profile)"/>
    <Var name="rollerCount" type="Integer" causality="parameter" variability="fixed" min="1" max="40" start="9"
         description="Number of rollers (see the documentation for how the default follows from the fit and assembly conditions)"/>
    <Var name="gearModule" type="Real" unit="m" displayUnit="mm" causality="parameter" variability="fixed" min="0"
         start="0.5 mm" description="Module of the synchronizing gears"/>
    <Var name="rollerGearTeeth" type="Integer" causality="parameter" variability="fixed" min="1" start="20"
         description="Teeth of each roller gear"/>
    <Var name="matingGearTeeth" type="Integer" causality="parameter" variability="fixed" min="1" start="90"
         description="Teeth of the gear the roller gears mesh with"/>
    <Var name="lead" type="Real" unit="m" displayUnit="mm" causality="calculatedParameter" variability="fixed" description="Lead: travel of the translating member per revolution of the driven member"
         inputs="" initial="pitch screwStarts"/>
    <Var name="axialStiffness" type="Real" unit="N/m" displayUnit="N/um" causality="parameter" variability="tunable" min="0"
         start="4e8" description="Lumped axial stiffness of the stage between the rigid-body position and the translating member (must be positive)"/>
    <Var name="axialDamping" type="Real" unit="N.s/m" causality="parameter" variability="tunable" min="0"
         start="1e4" description="Lumped axial damping of the stage, parallel to axialStiffness"/>
    <Var name="rollerOrbitSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         description="Roller orbit (revolution) speed about the screw axis, rigid kinematics at the current drive speed"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration screwPitchDiameter rollerPitchDiameter"/>
    <Var name="rollerSpinSpeed" type="Real" unit="rad/s" displayUnit="rpm" causality="output" variability="continuous"
         description="Roller spin speed about its own axis relative to the carrier (magnitude convention of the seeds: positive for forward drive)"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration screwPitchDiameter rollerPitchDiameter"/>
    <Var name="threadAxialForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         description="Axial force transmitted by the threads of this stage (compliance force), positive pushing the translating member in +x"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage"/>
    <Var name="threadContactForce" type="Real" unit="N" displayUnit="kN" causality="output" variability="continuous"
         description="Mean normal thread contact force per roller and side, |threadAxialForce| / (rollerCount cos(beta) cos(lambda)), equal load sharing"
         inputs="/drive.speedCommand" initial="/drive.torqueDriven /ramp.duration /load.force @Stage"/>
    <Var name="deflection" type="Real" unit="m" displayUnit="um" causality="output" variability="continuous" description="Axial deflection of the stage compliance"
         inputs="" initial="/load.force /ramp.duration @Stage"/>
  </Group>

  <Group name="Intermediate" doc="Two-stage PRSM: primary nut, sleeve, thrust bearing and secondary hollow screw, translating together.">
    <Var name="mass" type="Real" unit="kg" causality="parameter" variability="fixed" min="0" start="150"
         description="Mass of the primary nut, sleeve and secondary hollow screw (must be positive)"/>
    <Var name="position" type="Real" unit="m" displayUnit="mm" causality="output" variability="continuous" description="Axial position of the primary nut (and of the secondary hollow screw)"
         inputs="" initial="/load.force /ramp.duration @Stage"/>
    <Var name="velocity" type="Real" unit="m/s" displayUnit="mm/s" causality="output" variability="continuous" description="Axial velocity of the primary nut"
         inputs="" initial=""/>
  </Group>
</Tables>
