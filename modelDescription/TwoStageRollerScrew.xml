<?xml version="1.0" encoding="UTF-8"?>
<!-- Two-stage planetary roller screw (seed 003): the primary screw is driven; its hexagonal end
     turns the secondary hollow screw; the primary nut pushes the secondary hollow screw through a
     thrust bearing; the secondary nut is fixed to the push rod (the translating member). -->
<Fmu modelIdentifier="TwoStageRollerScrew" mechanism="two-stage"
     modelName="Two-stage planetary roller screw"
     description="Two-stage planetary roller screw assembly (primary screw driven, push rod translates at the sum of both stages): rigid-body kinematics of the paper Two-Stage's design with elastic threads per stage (tooth deformation, Hertz contact, load distribution over the threads), strength and stepped-column buckling checks, drive port in speed or torque causality, load port">
  <DefaultExperiment startTime="0" stopTime="2.7" stepSize="1e-3"/>
  <Use group="Drive" prefix="drive."/>
  <Use group="Load" prefix="load."/>
  <Use group="Ramp" prefix="ramp."/>
  <Use group="Solver" prefix="solver."/>
  <Use group="Transmission" prefix=""/>
  <Use group="Energy" prefix="energy."/>
  <Use group="Material" prefix="material."/>
  <Use group="Strength" prefix="strength."/>
  <Use group="Dynamics" prefix="dynamics."/>
  <Use group="Stroke" prefix="stroke."/>
  <Use group="Speed" prefix="speed."/>
  <Use group="Rating" prefix="rating."/>
  <Use group="Roller" size="11" prefix="stage1." field="roller1"/>
  <Use group="Roller" size="10" prefix="stage2." field="roller2"/>
  <Use group="Intermediate" prefix="intermediate."/>
  <Use group="Stage" size="40" prefix="stage1." field="stage1"/>
  <Use group="Stage" size="79" prefix="stage2." field="stage2"/>
  <!-- Baseline of seed 003: primary screw at 800 deg/s. The load is our choice (seed 003 gives
       none for its simulation): 100 kN resisting. Ramp over the first screw revolution
       (0.9 s at 800 deg/s), three revolutions in all (2.7 s). -->
  <Set name="drive.speedCommand" start="800 deg/s"/>
  <Set name="drive.inertia" start="0.6"/>
  <Set name="load.force" start="-100 kN"/>
  <Set name="load.mass" start="100" description="Mass of the secondary nut, push rod and payload (must be positive)"/>
  <Set name="ramp.duration" start="0.9"/>
  <!-- Slower thread modes than the single-stage designs: a longer real-time substep suffices. -->
  <Set name="solver.fixedStep" start="5e-5"/>
  <Set name="energy.stored" initial="/load.force /ramp.duration /drive.speedCommand /drive.torqueDriven /drive.inertia /load.mass /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="load.position" initial="/load.force /ramp.duration /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="transmissionError" description="Transmission error of the push rod: load.position minus rigidPosition" initial="/load.force /ramp.duration /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <!-- seed 003 Table 1, stage 1 -->
  <Set name="stage1.screwPitchDiameter" start="99 mm"/>
  <Set name="stage1.rollerPitchDiameter" start="33 mm"/>
  <Set name="stage1.pitch" start="4 mm"/>
  <Set name="stage1.screwStarts" start="5"/>
  <Set name="stage1.nutStarts" start="5"/>
  <Set name="stage1.flankAngle" start="45 deg"/>
  <Set name="stage1.gearModule" start="1 mm" description="Module of the synchronizing gears (seed 003 gives none; 1 mm assumed)"/>
  <Set name="stage1.rollerGearTeeth" start="33"/>
  <Set name="stage1.matingGearTeeth" start="165" description="Teeth of each ring gear in the primary nut"/>
  <Set name="stage1.rollerCount" start="11"/>
  <Set name="stage1.lead" description="Lead n_s P of stage 1: primary nut travel per primary screw revolution"/>
  <Set name="stage1.axialDamping" start="9.5e4"/>
  <!-- seed 003 Table 1, stage 2 -->
  <Set name="stage2.screwPitchDiameter" start="150 mm"/>
  <Set name="stage2.rollerPitchDiameter" start="50 mm"/>
  <Set name="stage2.pitch" start="4 mm"/>
  <Set name="stage2.screwStarts" start="5"/>
  <Set name="stage2.nutStarts" start="5"/>
  <Set name="stage2.flankAngle" start="45 deg"/>
  <Set name="stage2.gearModule" start="1 mm" description="Module of the synchronizing gears (seed 003 gives none; 1 mm assumed)"/>
  <Set name="stage2.rollerGearTeeth" start="50"/>
  <Set name="stage2.matingGearTeeth" start="250" description="Teeth of each ring gear in the secondary nut"/>
  <Set name="stage2.rollerCount" start="10"/>
  <Set name="stage2.lead" description="Lead n_s P of stage 2: secondary nut travel relative to the secondary hollow screw per revolution"/>
  <Set name="stage2.axialDamping" start="1e5"/>
  <!-- Elastic threads: engaged threads = roller length / pitch (seed 003 Table 1: 160 and
       317 mm); nut outer diameters assumed; the secondary screw is hollow with the primary
       screw's pitch diameter as bore (seed 003's sigma_2). -->
  <!-- Crest heights over the pitch line, seed 003 Table 1, the smallest of screw, roller and
       nut: stage 1 roller (34.30 - 33.00) / 2 = 0.65 mm (screw 0.675, nut 0.775); stage 2
       screw (150.39 - 150.00) / 2 = 0.195 mm (roller 0.90, nut 0.40), over the 4 mm pitch. -->
  <Set name="stage1.addendumRatio" start="0.1625"/>
  <Set name="stage2.addendumRatio" start="0.04875"/>
  <Set name="stage1.engagedThreads" start="40" max="40"/>
  <Set name="stage1.rollerThreadLength" start="160 mm"/>
  <Set name="stage1.threadChamfer" start="2 mm"/>
  <Set name="stage1.nutOuterDiameter" start="220 mm"/>
  <Set name="stage1.screwLength" start="1680 mm"/>
  <Set name="stage1.maxLoad" start="300 kN"/>
  <Set name="stage2.engagedThreads" start="79" max="79"/>
  <Set name="stage2.rollerThreadLength" start="316 mm"/>
  <Set name="stage2.threadChamfer" start="2 mm"/>
  <Set name="stage2.nutOuterDiameter" start="330 mm"/>
  <Set name="stage2.screwBore" start="99 mm"/>
  <Set name="stage2.screwLength" start="1557 mm"/>
  <Set name="stage2.maxLoad" start="300 kN"/>
  <!-- Roller level (assumed: seed 003 gives no gear, journal or cage data). -->
  <Set name="stage1.gearFaceWidth" start="10 mm"/>
  <Set name="stage1.journalDiameter" start="25 mm"/>
  <Set name="stage1.cageMass" start="0.5"/>
  <Set name="stage1.cageInertia" start="2.2e-3"/>
  <Set name="stage2.gearFaceWidth" start="10 mm"/>
  <Set name="stage2.journalDiameter" start="40 mm"/>
  <Set name="stage2.cageMass" start="0.8"/>
  <Set name="stage2.cageInertia" start="8e-3"/>
  <!-- Erection actuator under compression: fixed at the base, free at the push rod (seed 003). -->
  <Set name="strength.endFactor" start="2"/>
  <!-- Operating envelope: nut lengths assumed (seed 003 gives the roller lengths 160 and
       317 mm only); strokes 1480 + 1197 mm; the push rod starts at 1300 mm; whirling with the
       column's supports (fixed at the base, free at the push rod); the stop damping scaled
       to the push rod's mass. -->
  <Set name="stage1.nutLength" start="200 mm"/>
  <Set name="stage2.nutLength" start="360 mm"/>
  <Set name="stroke.startPosition" start="1300 mm"/>
  <Set name="stroke.stopDamping" start="1e6"/>
  <Set name="speed.supportFactor" start="3.516"/>
  <Set name="stage2.memberFreeLength" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stage2.memberStiffness" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stage2.memberDeflection" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stage2.stageStiffness" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="actuatorStiffness" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stage2.nutFrictionAxial" initial="/drive.torqueDriven /ramp.duration /load.force /stroke.startPosition @Intermediate @Stage @Roller @Material @Dynamics"/>
  <Set name="stroke.remainingForward" initial="@Stroke /load.force /ramp.duration @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stroke.remainingBackward" initial="@Stroke /load.force /ramp.duration @Intermediate @Stage @Roller @Dynamics @Material"/>
  <Set name="stroke.stopForce" initial="@Stroke /load.force /ramp.duration @Intermediate @Stage @Roller @Dynamics @Material"/>
</Fmu>
