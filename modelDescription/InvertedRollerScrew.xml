<?xml version="1.0" encoding="UTF-8"?>
<!-- Inverted planetary roller screw (seeds 001/002): the nut is driven, the screw translates
     without rotating, gears on the screw mesh with the roller gears, a cage holds the rollers. -->
<Fmu modelIdentifier="InvertedRollerScrew" mechanism="inverted"
     modelName="Inverted planetary roller screw"
     description="Inverted planetary roller screw mechanism (nut driven, screw translates): rigid-body kinematics of the design of the papers Inverted Assemblies and Inverted Comprehensive with elastic threads (tooth deformation, Hertz contact, load distribution over the threads), strength and buckling checks, drive port in speed or torque causality, load port">
  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="1e-4"/>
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
  <Use group="Roller" size="9" prefix="" field="roller"/>
  <Use group="Stage" size="12" prefix="" field="stage"/>
  <!-- Baseline of seeds 001/002: 1200 rpm nut speed, 20 kN screw load, ramped over the first
       nut revolution (0.1 s at 1200 rpm), three nut revolutions in all (0.2 s). -->
  <Set name="drive.speedCommand" start="1200 rpm"/>
  <Set name="drive.inertia" start="2e-4"/>
  <Set name="load.force" start="-20 kN"/>
  <Set name="load.mass" start="5"/>
  <Set name="ramp.duration" start="0.1"/>
  <!-- seed 001 Table 1 -->
  <Set name="screwPitchDiameter" start="22.5 mm"/>
  <Set name="rollerPitchDiameter" start="7.5 mm"/>
  <Set name="pitch" start="1.5 mm"/>
  <Set name="screwStarts" start="3"/>
  <Set name="nutStarts" start="3"/>
  <Set name="flankAngle" start="45 deg"/>
  <Set name="gearModule" start="0.5 mm"/>
  <Set name="rollerGearTeeth" start="15"/>
  <Set name="matingGearTeeth" start="45" description="Teeth of each gear on the screw (module times teeth = screw pitch diameter)"/>
  <Set name="rollerCount" start="9"/>
  <Set name="lead" initial="pitch nutStarts" description="Lead n_n P: screw travel per nut revolution (seed 001 Eq. for v_sz)"/>
  <Set name="axialDamping" start="7.7e3"/>
  <!-- Elastic threads and strength (assumptions where seeds 001/002 give nothing) -->
  <Set name="engagedThreads" start="12" max="12"/>
  <Set name="rollerThreadLength" start="18 mm"/>
  <Set name="nutOuterDiameter" start="50 mm"/>
  <Set name="screwLength" start="300 mm"/>
  <Set name="maxLoad" start="60 kN"/>
  <Set name="strength.endFactor" start="1"/>
  <!-- Operating envelope: the nut's threaded length is assumed (seeds 001/002 give none);
       the rollers (24 mm with their gears) travel 126 mm in it; the screw starts mid-stroke. -->
  <Set name="nutLength" start="150 mm"/>
  <Set name="stroke.startPosition" start="63 mm"/>
</Fmu>
