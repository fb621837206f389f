"""A co-simulation system as data: components (FMU file + parameter values), connections,
system inputs, the default experiment. The same description writes an SSP (`cosim.ssp`) and
builds a `Master` (`build_master`), and an SSP read back gives it again (`ssp.read_ssp`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from .component import Component
from .master import Connection, Master


@dataclass
class ComponentSpec:
    fmu: str  # path of the .fmu file
    parameters: dict = field(default_factory=dict)  # variable name -> value (bool/int/float)


@dataclass
class SystemDescription:
    name: str
    components: dict  # name -> ComponentSpec, in stepping order for Jacobi (irrelevant there)
    connections: list  # Connection
    inputs: dict = field(default_factory=dict)  # system input connector -> ("comp.var", unit)
    outputs: dict = field(default_factory=dict)  # extra output connectors: comp -> [var, ...]
    start_time: float = 0.0
    stop_time: float = 0.5
    step_size: float = 1e-4
    description: str = ""

    def parameter_values(self) -> dict:
        """Hierarchical names ("screw.drive.inertia") -> values, as in a system-level SSV."""
        return {f"{c}.{k}": v for c, spec in self.components.items() for k, v in spec.parameters.items()}


def build_master(desc: SystemDescription, signals=None, record=(), nominals=None,
                 fmu_override=None) -> Master:
    """Instantiate the components of `desc` and a Master over them.

    signals: {system input connector name: f(t)} drive the connected component inputs.
    record: extra "component.variable" names (the declared output connectors are recorded too).
    fmu_override: {component: fmu path} replaces the file (e.g. a rebuilt FMU)."""
    comps = []
    try:
        for name, spec in desc.components.items():
            path = (fmu_override or {}).get(name, spec.fmu)
            comps.append(Component(name, path, spec.parameters))
        sig = {}
        for conn_name, f in (signals or {}).items():
            if conn_name not in desc.inputs:
                raise KeyError(f"{desc.name}: no system input {conn_name!r} (has {list(desc.inputs)})")
            sig[desc.inputs[conn_name][0]] = f
        rec = list(record)
        for comp, vars_ in desc.outputs.items():
            rec.extend(f"{comp}.{v}" for v in vars_ if f"{comp}.{v}" not in rec)
        return Master(comps, desc.connections, record=rec, nominals=nominals, signals=sig)
    except Exception:
        for c in comps:
            c.close()
        raise


__all__ = ["ComponentSpec", "SystemDescription", "build_master", "Connection"]
