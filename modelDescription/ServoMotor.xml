<?xml version="1.0" encoding="UTF-8"?>
<!-- Permanent-magnet synchronous servo motor with its current loops, the drive of the inverted
     roller screw in the closed-loop co-simulation. The default experiment: the rigid torque
     output against a locked shaft (shaft.speed = 0), a torque command step of 5 N m at t = 0
     (3.125 A): the q current follows i_ref (1 - exp(-w_c t)), w_c = 2 pi 1000 rad/s. -->
<Fmu modelIdentifier="ServoMotor" mechanism="servo motor"
     modelName="Permanent-magnet synchronous servo motor with current control"
     description="PMSM in the rotor dq frame (Krause et al.) with continuous-time PI current loops (pole-zero cancellation, decoupling feedforward, voltage limit V_dc / sqrt 3 with d-axis priority, anti-windup), smooth Coulomb and viscous friction, torque or current command; shaft causality torque output (rigid or through a compliant coupling) or speed output; energy integrals">
  <DefaultExperiment startTime="0" stopTime="0.05" stepSize="1e-4"/>
  <Use group="ServoMotor" prefix=""/>
  <Use group="ServoShaft" prefix="shaft."/>
  <Use group="ServoRotor" prefix="rotor."/>
  <Use group="ServoCoupling" prefix="coupling."/>
  <Use group="ServoFriction" prefix="friction."/>
  <Use group="ServoCurrentLoop" prefix="currentLoop."/>
  <Use group="ServoEnergy" prefix="energy."/>
  <Use group="ServoSolver" prefix="solver."/>
</Fmu>
