<?xml version="1.0" encoding="UTF-8"?>
<!-- Cascaded position (P + velocity feedforward) and speed (PI + acceleration feedforward)
     controller with a trapezoidal or jerk-limited profile generator, for the servo axis of the
     inverted roller screw. The default experiment is the open-loop reference generation: a
     10 mm double-S move at 90 mm/s, 3 m/s2, 300 m/s3 (0.1511 s) with the measured inputs at
     rest (0), so that the loop outputs run into their limits while the references are exact. -->
<Fmu modelIdentifier="PositionController" mechanism="controller"
     modelName="Cascaded position and speed controller"
     description="Servo position controller: profile generator (trapezoidal or jerk-limited double S), proportional position loop with velocity feedforward, PI speed loop with acceleration feedforward, speed and torque limits, back-calculation anti-windup; continuous or sampled with zero-order hold">
  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="1e-3"/>
  <Use group="PositionController" prefix="" size="8"/>
</Fmu>
