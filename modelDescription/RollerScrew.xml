<?xml version="1.0" encoding="UTF-8"?>
<!-- Standard planetary roller screw (seed 000): the screw is driven, the nut translates, ring
     gears in the nut mesh with the roller gears, a carrier holds the rollers. -->
<Fmu modelIdentifier="RollerScrew" mechanism="standard"
     modelName="Standard planetary roller screw"
     description="Standard planetary roller screw mechanism (screw driven, nut translates): rigid-body kinematics of the paper Coupled Excitation's design (made consistent) with elastic threads (tooth deformation, Hertz contact, load distribution over the threads), strength and buckling checks, drive port in speed or torque causality, load port">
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
  <Use group="Roller" size="10" prefix="" field="roller"/>
  <Use group="Stage" size="12" prefix="" field="stage"/>
  <!-- Baseline operating point (our choice; seed 000 states no speed or load):
       the inverted design's 1200 rpm and 20 kN resisting load. -->
  <Set name="drive.speedCommand" start="1200 rpm"/>
  <Set name="drive.inertia" start="2e-4"/>
  <Set name="load.force" start="-20 kN"/>
  <Set name="load.mass" start="5"/>
  <Set name="ramp.duration" start="0.1"/>
  <!-- seed 000's design table with the roller and screw made consistent: as printed (screw,
       nut, roller 25/45/10 mm, 5/5/1 starts) the nut helix differs from the roller's
       (n_n / d_n != n_r / d_r), so the rollers could not stay locked to the nut and a
       roller-level model jams. We keep the nut (45 mm, 5 starts, ring gear of 90 teeth),
       the pitch, starts, flank angle and module, and take d_r = d_n / n_n = 9 mm,
       d_s = d_n - 2 d_r = 27 mm. -->
  <Set name="screwPitchDiameter" start="27 mm"/>
  <Set name="rollerPitchDiameter" start="9 mm"/>
  <Set name="pitch" start="2.5 mm"/>
  <Set name="screwStarts" start="5"/>
  <Set name="nutStarts" start="5"/>
  <Set name="flankAngle" start="45 deg"/>
  <Set name="gearModule" start="0.5 mm"/>
  <Set name="rollerGearTeeth" start="18"/>
  <Set name="matingGearTeeth" start="90" description="Teeth of each ring gear in the nut (module times teeth = nut pitch diameter)"/>
  <Set name="rollerCount" start="10"/>
  <Set name="lead" description="Lead n_s P: nut travel per screw revolution (seed 003 Eq. for v_N)"/>
  <Set name="axialDamping" start="9e3"/>
  <!-- Elastic threads and strength (assumptions where seed 000 gives nothing) -->
  <Set name="engagedThreads" start="12" max="12"/>
  <Set name="rollerThreadLength" start="30 mm"/>
  <!-- Discrete engagement: a chamfer of half a pitch at each roller thread end -->
  <Set name="threadChamfer" start="1.25 mm"/>
  <Set name="nutOuterDiameter" start="60 mm"/>
  <Set name="screwLength" start="500 mm"/>
  <Set name="maxLoad" start="60 kN"/>
  <Set name="strength.endFactor" start="1"/>
  <!-- Roller level: journals below the gear root (8 mm), cage on an 18 mm orbit. -->
  <Set name="journalDiameter" start="6 mm"/>
  <Set name="cageMass" start="0.04"/>
  <Set name="cageInertia" start="1.3e-5"/>
  <!-- Operating envelope: the nut travels along the screw's 500 mm, starting mid-stroke. -->
  <Set name="stroke.startPosition" start="220 mm"/>
</Fmu>
