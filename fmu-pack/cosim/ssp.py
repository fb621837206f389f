"""SSP 1.0 (System Structure and Parameterization, Modelica Association 2019) for a
`SystemDescription`: write, validate, read back, and run through fmpy's simulate_ssp.

The archive: `SystemStructure.ssd` (one system: components of type
application/x-fmu-sharedlibrary with their input/output connectors and a ParameterBinding each,
the connections, any system input connectors, a DefaultExperiment with the communication step
as the Open Simulation Platform's annotation), `resources/<Fmu>.fmu` (one copy per FMU file)
and `resources/<component>.ssv`: the values the system sets on that component, with the FMU's
own variable names (SSP 1.0 section 5.3: a binding on the component applies its set to the
component's variables). Each value carries a description: what the variable is and the FMU's
default it replaces, or, for the start value of a connected input, which output it starts
equal to. Bound per component because that is what engines apply: libcosim reads
ParameterBindings only on components, and takes the first set of each. fmpy applies no
ParameterBinding by itself, so `fmpy_parameter_set` passes the file's values to its
`simulate_ssp(parameter_set=...)` with the hierarchical names that function matches
("screw.drive.inertia"), typed (fmpy's set_value turns any string, "false" included, into True
for a Boolean).
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

from .master import Connection
from .system import ComponentSpec, SystemDescription

NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
# The Open Simulation Platform's annotation of the DefaultExperiment (libcosim's SSP parser):
# the fixed communication step, so that libcosim runs the archive at the step it was made for.
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"

# SI base-unit exponents of the units used on connectors and parameters (SSP's ssc:Unit).
_UNITS = {
    "m": dict(m=1), "m/s": dict(m=1, s=-1), "rad": dict(rad=1), "rad/s": dict(rad=1, s=-1),
    "N": dict(kg=1, m=1, s=-2), "N.m": dict(kg=1, m=2, s=-2), "kg.m2": dict(kg=1, m=2),
    "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1), "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1),
    "s": dict(s=1), "A": dict(A=1), "V": dict(kg=1, m=2, s=-3, A=-1), "W": dict(kg=1, m=2, s=-3),
    "J": dict(kg=1, m=2, s=-2), "kg": dict(kg=1), "N/m": dict(kg=1, s=-2),
}


def _md(path):
    from .component import extract_fmu

    return extract_fmu(path)[1]


def _fmt(value, typ):
    if typ == "Boolean":
        return "true" if value else "false"
    if typ == "Integer":
        return str(int(value))
    return repr(float(value))  # shortest round-trip repr: read back bit-identically


def _unit(v):
    return getattr(v, "unit", None) or (getattr(v, "declaredType", None) and v.declaredType.unit)


def write_ssp(desc: SystemDescription, path) -> str:
    """Write `desc` as an SSP archive at `path`; returns the path."""
    from lxml import etree

    E = {k: (lambda tag, k=k, **a: etree.Element(f"{{{NS[k]}}}{tag}", **a)) for k in NS}
    units_used = set()
    mds = {name: _md(spec.fmu) for name, spec in desc.components.items()}
    resources = {}  # component -> resources/<file>
    for name, spec in desc.components.items():
        fname = Path(spec.fmu).name
        src = f"resources/{fname}"
        for other, s in resources.items():
            if s == src and os.path.abspath(desc.components[other].fmu) != os.path.abspath(spec.fmu):
                src = f"resources/{name}_{fname}"
        resources[name] = src

    # osp declared on the root: libcosim's parser reads every child of osp:Algorithm as an
    # algorithm, an xmlns attribute there included
    root = E["ssd"]("SystemStructureDescription", nsmap={**NS, "osp": OSP_NS}, version="1.0",
                    name=desc.name)
    system = E["ssd"]("System", name=desc.name)
    if desc.description:
        system.set("description", desc.description)
    root.append(system)

    def connector(name, kind, var):
        c = E["ssd"]("Connector", name=name, kind=kind)
        typ = {"Enumeration": "Integer"}.get(var.type, var.type)
        t = E["ssc"](typ)
        u = _unit(var) if typ == "Real" else None
        if u in _UNITS:  # only units the Units element defines
            t.set("unit", u)
            units_used.add(u)
        c.append(t)
        return c

    # system input connectors
    if desc.inputs:
        conns = E["ssd"]("Connectors")
        for cname, (target, _unit_name) in desc.inputs.items():
            comp, var = target.split(".", 1)
            variables = {v.name: v for v in mds[comp].modelVariables}
            conns.append(connector(cname, "input", variables[var]))
        system.append(conns)
    ssv_names = {name: f"resources/{name}.ssv" for name in desc.components}
    elements = E["ssd"]("Elements")
    for name, spec in desc.components.items():
        md = mds[name]
        vars_ = {v.name: v for v in md.modelVariables}
        comp = E["ssd"]("Component", name=name, type="application/x-fmu-sharedlibrary",
                        source=resources[name])
        cs = E["ssd"]("Connectors")
        ins = [c.input for c in desc.connections if c.dst == name]
        ins += [t.split(".", 1)[1] for t, _ in desc.inputs.values() if t.split(".", 1)[0] == name]
        outs = []
        for c in desc.connections:
            if c.src == name and c.output not in outs:
                outs.append(c.output)
        outs += [v for v in desc.outputs.get(name, []) if v not in outs]
        for n in ins:
            cs.append(connector(n, "input", vars_[n]))
        for n in outs:
            cs.append(connector(n, "output", vars_[n]))
        comp.append(cs)
        if spec.parameters:
            pb = E["ssd"]("ParameterBindings")
            pb.append(E["ssd"]("ParameterBinding", source=ssv_names[name]))
            comp.append(pb)
        elements.append(comp)
    system.append(elements)

    connections = E["ssd"]("Connections")
    for cname, (target, _u) in desc.inputs.items():
        comp, var = target.split(".", 1)
        connections.append(E["ssd"]("Connection", startConnector=cname, endElement=comp,
                                    endConnector=var))
    for c in desc.connections:
        connections.append(E["ssd"]("Connection", startElement=c.src, startConnector=c.output,
                                    endElement=c.dst, endConnector=c.input))
    system.append(connections)

    # one parameter set per component
    sources = {(c.dst, c.input): (c.src, c.output) for c in desc.connections}
    ssv_docs = {name: _parameter_set(E, name, spec, mds[name], sources)
                for name, spec in desc.components.items() if spec.parameters}

    if units_used:
        root.append(_units_element(E, units_used))
    de = E["ssd"]("DefaultExperiment", startTime=repr(desc.start_time), stopTime=repr(desc.stop_time))
    ann = E["ssd"]("Annotations")
    a = E["ssc"]("Annotation", type="com.opensimulationplatform")
    alg = etree.SubElement(a, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(desc.step_size))
    ann.append(a)
    de.append(ann)
    root.append(de)

    path = str(path)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    tmp = path + ".tmp"
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", etree.tostring(root, pretty_print=True,
                                                           xml_declaration=True, encoding="UTF-8"))
        for name, ps in ssv_docs.items():
            zf.writestr(ssv_names[name], etree.tostring(ps, pretty_print=True, xml_declaration=True,
                                                        encoding="UTF-8"))
        done = set()
        for name, spec in desc.components.items():
            if resources[name] not in done:
                zf.write(spec.fmu, resources[name])
                done.add(resources[name])
    os.replace(tmp, path)
    return path


def _parameter_set(E, name, spec, md, sources):
    """The ssv:ParameterSet of component `name`: its values under the FMU's variable names,
    each described (the variable, and the FMU default it replaces or, for a connected input's
    start value, the output it starts equal to)."""
    vars_ = {v.name: v for v in md.modelVariables}
    ps = E["ssv"]("ParameterSet", nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]}, version="1.0",
                  name=f"{name} parameters",
                  description=f"The values the system sets on component {name!r} "
                              f"({md.coSimulation.modelIdentifier}.fmu); every other variable "
                              "keeps the FMU's start value.")
    params = E["ssv"]("Parameters")
    units = set()
    for k, value in spec.parameters.items():
        v = vars_[k]
        typ = {"Enumeration": "Integer"}.get(v.type, v.type)
        if (name, k) in sources:
            src, out = sources[name, k]
            why = (f"start value of the connected input: what output {out} of component {src} "
                   "puts out at the start time (so that an importer that does not propagate "
                   "outputs during the initialization starts from the same state)")
        else:
            why = f"FMU default {v.start}" if v.start is not None else "no FMU default"
        p = E["ssv"]("Parameter", name=k, description=f"{v.description or k} [{why}]")
        t = E["ssv"](typ, value=_fmt(value, typ))
        u = _unit(v) if typ == "Real" else None
        if u in _UNITS:
            t.set("unit", u)
            units.add(u)
        p.append(t)
        params.append(p)
    ps.append(params)
    if units:
        ps.append(_units_element(E, units, "ssv"))
    return ps


def _units_element(E, names, ns="ssd"):
    units = E[ns]("Units")
    for u in sorted(names):
        exps = _UNITS.get(u)
        if exps is None:
            continue
        el = E["ssc"]("Unit", name=u)
        el.append(E["ssc"]("BaseUnit", **{k: str(v) for k, v in exps.items()}))
        units.append(el)
    return units


def schema_dir() -> Path:
    import fmpy.ssp

    return Path(fmpy.ssp.__file__).parent / "schema"


def validate_ssp(path) -> list[str]:
    """Validate SystemStructure.ssd against SystemStructureDescription.xsd (SSP 1.0) and every
    .ssv against SystemStructureParameterValues.xsd with lxml; returns the error messages
    (empty: valid)."""
    from lxml import etree

    errors = []
    sd = schema_dir()
    schemas = {"ssd": etree.XMLSchema(file=str(sd / "SystemStructureDescription.xsd")),
               "ssv": etree.XMLSchema(file=str(sd / "SystemStructureParameterValues.xsd"))}
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        if "SystemStructure.ssd" not in names:
            return ["no SystemStructure.ssd in the archive"]
        for n in names:
            kind = "ssd" if n.endswith(".ssd") else "ssv" if n.endswith(".ssv") else None
            if kind is None:
                continue
            doc = etree.fromstring(zf.read(n))
            if not schemas[kind].validate(doc):
                errors += [f"{n}:{e.line}: {e.message}" for e in schemas[kind].error_log]
    return errors


def _typed(value: str, typ: str):
    if typ == "Boolean":
        return value.strip().lower() in ("true", "1")
    if typ in ("Integer", "Enumeration"):
        return int(value)
    return float(value)


def read_ssp(path, unzip_dir=None) -> SystemDescription:
    """An SSP written by `write_ssp` (one flat system of FMU components, system-level or
    component-level parameter bindings, system input connectors) back as a SystemDescription;
    the FMUs are extracted to `unzip_dir` (default: a temporary folder)."""
    from fmpy.ssp.ssd import Component as SspComponent, read_ssd

    ssd = read_ssd(str(path))  # validates against the schema too
    unzip_dir = unzip_dir or tempfile.mkdtemp(prefix="cosim-ssp-")
    with zipfile.ZipFile(path) as zf:
        zf.extractall(unzip_dir)
    system = ssd.system
    comps = {}
    for el in system.elements:
        if not isinstance(el, SspComponent):
            raise ValueError(f"{path}: only FMU components are supported, not {el!r}")
        comps[el.name] = ComponentSpec(fmu=str(Path(unzip_dir) / el.source), parameters={})
    # component-level bindings first, the system level takes precedence (SSP 1.0, 5.3)
    for el in system.elements:
        for b in el.parameterBindings:
            for ps in b.parameterValues:
                for p in ps.parameters:
                    comps[el.name].parameters[p.name] = _typed(p.value, p.type)
    for b in system.parameterBindings:
        for ps in b.parameterValues:
            for p in ps.parameters:
                comp, var = p.name.split(".", 1)
                if comp not in comps:
                    raise ValueError(f"{path}: parameter {p.name}: no component {comp!r}")
                comps[comp].parameters[var] = _typed(p.value, p.type)
    connections, inputs = [], {}
    sys_inputs = {c.name for c in system.connectors if c.kind == "input"}
    for c in system.connections:
        if c.startElement is None:
            if c.startConnector not in sys_inputs:
                raise ValueError(f"{path}: connection from unknown system connector {c.startConnector}")
            inputs[c.startConnector] = (f"{c.endElement}.{c.endConnector}", None)
        elif c.endElement is None:
            continue  # a system output: nothing to drive
        else:
            connections.append(Connection(c.startElement, c.startConnector, c.endElement,
                                          c.endConnector))
    connected = {(c.src, c.output) for c in connections}
    outputs = {}
    for el in system.elements:
        extra = [c.name for c in el.connectors if c.kind == "output" and (el.name, c.name) not in connected]
        if extra:
            outputs[el.name] = extra
    from lxml import etree

    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    de = root.find("ssd:DefaultExperiment", namespaces=NS)
    start = float(de.get("startTime", 0.0)) if de is not None else 0.0
    stop = float(de.get("stopTime", 1.0)) if de is not None else 1.0
    return SystemDescription(name=ssd.name, components=comps, connections=connections,
                             inputs=inputs, outputs=outputs, start_time=start, stop_time=stop,
                             description=system.description or "")


def fmpy_parameter_set(path):
    """The parameter set of the SSP file at `path` (system-level .ssv and component-level
    bindings, with hierarchical names) as an fmpy ParameterSet with typed values, for
    `fmpy.ssp.simulation.simulate_ssp(parameter_set=...)`."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    desc = read_ssp(path, unzip_dir=tempfile.mkdtemp(prefix="cosim-ssp-params-"))
    ps = ParameterSet(name="parameters")
    for name, value in desc.parameter_values().items():
        typ = "Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int) else "Real"
        ps.parameters.append(Parameter(name=name, type=typ, value=value))
    return ps


def simulate_with_fmpy(path, stop_time, step_size, signals=None):
    """fmpy.ssp.simulation.simulate_ssp over the SSP at `path` with the file's parameters.
    signals: {system input: f(t)}. fmpy copies a system input to the component only after the
    step from t (its "apply connections"), so a component sees the value set at t - h during
    the step from t; the functions given are therefore shifted by one step (f(t + h)) so that
    the step from t holds f(t), as in `Master`. Returns fmpy's structured array: row k holds
    the values after the step from t_k = k h, under the name of that start time t_k."""
    from fmpy.ssp.simulation import simulate_ssp

    inp = {k: (lambda t, f=f: f(t + step_size)) for k, f in (signals or {}).items()}
    return simulate_ssp(str(path), stop_time=stop_time, step_size=step_size,
                        parameter_set=fmpy_parameter_set(path), input=inp)
