<?xml version="1.0" encoding="UTF-8"?>
<!-- A force-time table, piecewise linear and held outside: the load of the servo axis. The
     default ramps a resisting 20 kN load in over 50 ms and holds it; the default experiment
     runs 0.2 s. -->
<Fmu modelIdentifier="LoadProfile" mechanism="load profile"
     modelName="Piecewise-linear force profile"
     description="Axial force as a piecewise-linear function of time (up to 16 points, held before the first and after the last), the load of a closed-loop co-simulation">
  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="1e-3"/>
  <Use group="LoadProfile" prefix="" size="16"/>
  <Set name="profile.time[2]" start="0.05"/>
  <Set name="profile.force[2]" start="-20 kN"/>
</Fmu>
