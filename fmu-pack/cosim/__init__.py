"""Co-simulation of FMI 2.0 co-simulation FMUs: a component wrapper over fmpy's FMU2Slave
(`Component`), a master with fixed-step Jacobi / Gauss-Seidel and a variable-step scheme with
rollback through fmi2GetFMUstate / fmi2SetFMUstate (`Master`), SSP 1.0 systems (`ssp`), the
servo axis of the inverted roller screw (`servo_axis`) and the communication-step stability
study (`stability`)."""

from .component import Component, CosimError
from .master import Connection, Master, to_dataframe
from .system import ComponentSpec, SystemDescription, build_master

__all__ = ["Component", "CosimError", "Connection", "Master", "to_dataframe", "ComponentSpec",
           "SystemDescription", "build_master"]
