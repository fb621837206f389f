<?xml version="1.0" encoding="UTF-8"?>
<!-- Non-dimensional gear pair with backlash (Kahraman and Singh 1990), the reduced form of seed
     000's ring-gear / roller-gear subsystem, for nonlinear vibration analysis. Time is
     non-dimensional (tau = omega_n t). The default experiment runs 100 forcing periods of the
     default frequency ratio 1 (2 pi each) with 64 communication points per period. -->
<Fmu modelIdentifier="GearPair" mechanism="gear pair"
     modelName="Non-dimensional gear pair with backlash"
     description="Single-degree-of-freedom gear pair with backlash and time-varying mesh stiffness (Kahraman and Singh 1990; the roller gear subsystem of the paper Coupled Excitation, see references.md): dynamic transmission error in half-backlashes under mesh excitation, transitions through the backlash located exactly, tunable excitation for bifurcation sweeps with continuation">
  <DefaultExperiment startTime="0" stopTime="628.3185307179587" stepSize="0.09817477042468103"/>
  <Use group="GearPair" prefix=""/>
  <Use group="GearPairSolver" prefix="solver."/>
</Fmu>
