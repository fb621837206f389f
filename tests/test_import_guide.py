"""The import guide (fmu-pack/doc/import.md) against the FMUs it describes.

What the page quotes must exist, and with the properties it states:

- every backticked name that looks like an FMU variable is a variable of a built FMU, or is
  listed in the page's port table for an FMU not on this branch yet (then it is reported, not
  checked); the port table's names have the causality the table gives;
- the capability table's values are the `<CoSimulation>` attributes of every built FMU, and the
  log categories it names are those of every model description;
- the OMSimulator script's component variables (`axis.root.<component>.<variable>`) exist in
  the FMU the script loads for that component;
- repository files, FMU entries and relative links (with their anchors) exist;
- the Python examples run on the built FMUs, and what they print about themselves holds.
- the fmpy version the page names is the one pinned and run; an FMU without a binary for the
  platform is refused with the message the page quotes; fmu-pack's `--extra-binary` packs and
  refuses what the page says it does.

The FMUs checked are those of `modelDescription/` (conftest's FMU_NAMES, built into FMU_DIR);
the port table's FMUs that are not among them are skipped with a message naming them, so the
names of the servo axis FMUs are checked as soon as those FMUs are merged.
"""

import os
import re
import subprocess
import sys
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import FMU_NAMES, ROOT, fmu_dir

GUIDE = ROOT / "fmu-pack" / "doc" / "import.md"
TEXT = GUIDE.read_text()

# Files the page links to that other branches of this feature add (the co-simulation page and
# master); reported while missing, checked once present.
FROM_OTHER_BRANCHES = {
    "fmu-pack/doc/cosimulation.md",
    "fmu-pack/cosim",
    "fmu-pack/cosim/ssp.py",
}

# The servo axis's component names (ServoAxis.ssp, the OMSimulator script) and their FMUs.
COMPONENTS = {
    "controller": "PositionController",
    "motor": "ServoMotor",
    "screw": "InvertedRollerScrew",
    "load": "LoadProfile",
}

# Backticked words that look like variable names but are FMI or tool vocabulary.
FMI_PLATFORMS = {"win32", "win64", "linux32", "linux64", "darwin32", "darwin64"}
NOT_VARIABLES = FMI_PLATFORMS | {
    "modelIdentifier", "toleranceDefined", "fmuType", "fmuResourceLocation", "loggingOn",
    "allocateMemory", "freeMemory", "importFMU", "component.variable",
    "model.system.component.variable", "fixed", "tunable", "f", "startElement",
    "com.opensimulationplatform",
} | set(COMPONENTS)
VARIABLE = re.compile(r"^[a-z][A-Za-z0-9]*(?:\.[a-z][A-Za-z0-9]*|\[\d+\])*$")
FILE_EXT = re.compile(r"\.(md|rs|py|xml|toml|sh|txt|html|fmu|ssp|ssd|ssv|so|dll|dylib)$")
TOP_LEVEL = ("fmu-pack/", "src/", "tests/", "modelDescription/", "README.md", "build.rs",
             "Cargo.toml")


def _prose(text: str) -> str:
    """The page without its fenced code blocks."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def _code_blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", TEXT, flags=re.S | re.M)


SPANS = re.findall(r"`([^`\n]+)`", _prose(TEXT))


@lru_cache(maxsize=None)
def _md(name: str):
    path = fmu_dir() / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} not built: run `cargo run --release -p fmu-pack -- {fmu_dir()}`")
    return read_model_description(str(path))


def _variables(name: str) -> dict:
    return {v.name: v for v in _md(name).modelVariables}


def _port_table() -> dict[str, dict[str, list[str]]]:
    """FMU -> causality -> names, from the table under 'Ports of the servo axis FMUs'."""
    section = TEXT.split("## Ports of the servo axis FMUs", 1)[1].split("\n## ", 1)[0]
    table: dict[str, dict[str, list[str]]] = {}
    for fmu, causality, names in re.findall(r"^\| `(\w+)` \| (\w+) \| (.*) \|$", section, re.M):
        table.setdefault(fmu, {})[causality] = re.findall(r"`([^`]+)`", names)
    assert table, "the port table was not found"
    return table


PORTS = _port_table()
# The capability table: <CoSimulation> attribute -> the value the page gives.
CAPABILITIES = dict(re.findall(r"^\| `(\w+)` \| (\w+) \|",
                               TEXT.split("### Capability flags", 1)[1].split("\n#", 1)[0], re.M))


def test_the_fmpy_the_page_names_is_the_one_the_tests_run():
    # The page's fmpy steps, error messages and platform rules are those of the fmpy version it
    # names ("The fmpy steps were run (fmpy 0.3.32, the version in tests/requirements.txt)"):
    # every version the page names must be the one pinned and the one these tests import.
    import fmpy

    named = set(re.findall(r"fmpy (\d+\.\d+\.\d+)", TEXT))
    pinned = re.findall(r"^fmpy==(\S+)$", (ROOT / "tests" / "requirements.txt").read_text(), re.M)
    assert named and pinned == [fmpy.__version__] and named == set(pinned), (named, pinned, fmpy.__version__)


def test_an_fmu_without_a_binary_for_the_platform_is_refused_as_the_page_quotes(tmp_path, fmus):
    # "On Windows or macOS an importer finds no binary for its platform and refuses the FMU
    # (fmpy 0.3.32: "The FMU cannot be simulated on the current platform (win64)."": the
    # same FMU with its only binary moved to another platform's folder, on this machine.
    from fmpy import platform, simulate_fmu

    quoted = re.search(r'"(The FMU cannot be simulated on the current platform) \((\w+)\)\."',
                       " ".join(TEXT.split()))
    assert quoted, "the page's quote of fmpy's message"
    src, dst = fmus["GearPair"], tmp_path / "GearPair.fmu"
    other = "win64" if platform != "win64" else "linux64"
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w") as b:
        for item in a.infolist():
            name = item.filename.replace(f"binaries/{platform}/", f"binaries/{other}/")
            b.writestr(name, a.read(item.filename))
    with pytest.raises(Exception) as e:
        simulate_fmu(str(dst))
    assert str(e.value) == f"{quoted.group(1)} ({platform}).", str(e.value)


def _fmu_pack(out, *extra):
    """fmu-pack as the page runs it (cargo run --release -p fmu-pack -- OUT --extra-binary ...),
    with --no-build: the library is the one the FMUs under test were built from."""
    args = ["cargo", "run", "--release", "-q", "-p", "fmu-pack", "--", str(out), "--no-build"]
    for e in extra:
        args += ["--extra-binary", e]
    return subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_extra_binary_packs_and_refuses_as_the_page_says(tmp_path, fmus):
    # The page: "Each --extra-binary PLATFORM=LIBRARY (repeatable) adds
    # binaries/PLATFORM/<modelIdentifier>.dll (for win*), .dylib (for darwin*) or .so to each
    # FMU. It refuses linux64 (fmu-pack packs its own), a file whose format does not fit the
    # platform (a PE file for Windows, ELF for Linux, Mach-O for macOS), and a file that does not
    # export fmi2DoStep; for a folder name FMI 2.0 does not standardize it packs the file and
    # prints a note." The library at hand is this machine's ELF build, taken from an FMU.
    assert "--extra-binary PLATFORM=LIBRARY" in TEXT
    lib = tmp_path / "librollerscrew.so"
    with zipfile.ZipFile(fmus["GearPair"]) as z:
        lib.write_bytes(z.read("binaries/linux64/GearPair.so"))
    elf_as_dll = tmp_path / "rollerscrew.dll"
    elf_as_dll.write_bytes(lib.read_bytes())
    numpy_ext = next(Path(np.__file__).parent.rglob("*.so"))  # an ELF library without fmi2DoStep
    for extra, reason in ((f"linux64={lib}", "linux64"), (f"win64={elf_as_dll}", "needs a .dll"),
                          (f"linux32={numpy_ext}", "fmi2DoStep")):
        out = tmp_path / "refused"
        r = _fmu_pack(out, extra)
        assert r.returncode != 0 and reason in r.stderr, (extra, r.returncode, r.stderr)
        assert not out.exists(), f"{extra}: refused, but {out} was written"
    out = tmp_path / "packed"
    r = _fmu_pack(out, f"aarch64-linux={lib}")
    assert r.returncode == 0, r.stderr
    assert "aarch64-linux is not a platform folder FMI 2.0 defines" in r.stdout, r.stdout
    for name in FMU_NAMES:
        with zipfile.ZipFile(out / f"{name}.fmu") as z:
            assert z.read(f"binaries/aarch64-linux/{name}.so") == lib.read_bytes(), name
            assert f"binaries/linux64/{name}.so" in z.namelist(), name


@pytest.mark.parametrize("fmu", sorted(PORTS))
def test_port_table_names_exist_with_their_causality(fmu):
    if fmu not in FMU_NAMES:
        pytest.skip(f"{fmu} is not in modelDescription/ on this branch: its names are not checked")
    variables = _variables(fmu)
    wrong = []
    for causality, names in PORTS[fmu].items():
        for n in names:
            v = variables.get(n)
            if v is None:
                wrong.append(f"{n}: no such variable")
            elif v.causality != causality:
                wrong.append(f"{n}: causality {v.causality}, the table says {causality}")
    assert not wrong, f"{fmu}: {wrong}"


def _variable_spans() -> list[str]:
    out = []
    for s in SPANS:
        if s in NOT_VARIABLES or s.startswith(("fmi2", "log", "fmpy")) or s in CAPABILITIES:
            continue
        if VARIABLE.match(s) and not FILE_EXT.search(s):
            out.append(s)
    return sorted(set(out))


def test_every_quoted_variable_exists_or_waits_for_its_fmu():
    checked = [n for n in FMU_NAMES]
    known = {n: _variables(n) for n in checked}
    table_absent = {name for fmu, c in PORTS.items() if fmu not in FMU_NAMES
                    for names in c.values() for name in names}
    missing, waiting = [], []
    for s in _variable_spans():
        if any(s in vs for vs in known.values()):
            continue
        head, _, rest = s.partition(".")
        # "load." is also a group of the roller screws: a name with a group prefix of a built FMU
        # is that FMU's variable, not a component-prefixed name.
        group = any(v.startswith(head + ".") for vs in known.values() for v in vs)
        if head in COMPONENTS and rest and not group:
            fmu = COMPONENTS[head]
            if fmu in known:
                if rest not in known[fmu]:
                    missing.append(f"{s} ({rest} is not a variable of {fmu})")
            else:
                waiting.append(s)
            continue
        if s in table_absent:
            waiting.append(s)
        else:
            missing.append(s)
    assert not missing, (
        f"quoted as variables but in none of the FMUs checked ({', '.join(checked)}) and not in "
        f"the port table of an FMU still to come: {missing}")
    if waiting:
        print(f"not checked (their FMUs are not on this branch): {waiting}")


def test_capability_table_matches_every_model_description():
    assert len(CAPABILITIES) == 10, CAPABILITIES
    for name in FMU_NAMES:
        cs = _md(name).coSimulation
        for attr, value in CAPABILITIES.items():
            actual = getattr(cs, attr)
            if isinstance(actual, bool):
                actual = str(actual).lower()
            assert str(actual) == value, f"{name}: {attr} is {actual}, the page says {value}"


def test_log_categories_are_those_of_every_model_description():
    quoted = {s for s in SPANS if re.fullmatch(r"log[A-Z]\w+", s)}
    table = TEXT.split("### Logging", 1)[1].split("\n#", 1)[0]
    rows = set(re.findall(r"^\| `(log\w+)` \|", table, re.M))
    assert rows and quoted <= rows
    for name in FMU_NAMES:
        with zipfile.ZipFile(fmu_dir() / f"{name}.fmu") as z:
            xml = z.read("modelDescription.xml").decode()
        declared = set(re.findall(r'<Category name="(\w+)"', xml))
        assert declared == rows, f"{name}: LogCategories {sorted(declared)}"


def test_omsimulator_script_names_exist():
    (lua,) = _code_blocks("lua")
    loaded = dict(re.findall(r'oms_addSubModel\("axis\.root\.(\w+)", "dist/(\w+)\.fmu"\)', lua))
    assert loaded == COMPONENTS
    refs = re.findall(r'"axis\.root\.(\w+)\.([^"]+)"', lua)
    assert len(refs) >= 20
    missing, waiting = [], set()
    for comp, var in refs:
        fmu = loaded[comp]
        if fmu not in FMU_NAMES:
            waiting.add(fmu)
        elif var not in _variables(fmu):
            missing.append(f"{comp}.{var}")
    assert not missing, missing
    if waiting:
        print(f"OMSimulator script: names of {sorted(waiting)} not checked (not on this branch)")


def _slug(heading: str) -> str:
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def _anchors(md: Path) -> set[str]:
    return {_slug(h) for h in re.findall(r"^#+ (.*)$", md.read_text(), re.M)}


def test_files_and_links_exist():
    missing, waiting = [], []

    def check(rel: str, what: str):
        path = (ROOT / rel).resolve()
        key = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else rel
        if path.exists():
            return path
        (waiting if key.rstrip("/") in FROM_OTHER_BRANCHES else missing).append(f"{what} {rel}")
        return None

    for s in SPANS:
        if s.startswith(TOP_LEVEL):
            check(s.split(" ")[0], "file")
    for target in re.findall(r"\]\(([^)\s]+)\)", TEXT):
        if target.startswith(("http:", "https:", "#")):
            if target.startswith("#"):
                assert target[1:] in _anchors(GUIDE), f"anchor {target}"
            continue
        file, _, anchor = target.partition("#")
        path = check(str((GUIDE.parent / file).resolve().relative_to(ROOT)), "link")
        if path is not None and anchor:
            assert anchor in _anchors(path), f"{target}: no heading with anchor {anchor}"
    assert not missing, missing
    if waiting:
        print(f"not checked yet (added by other branches): {waiting}")


def test_fmu_entries_the_page_names_are_in_the_fmus():
    for name in FMU_NAMES:
        with zipfile.ZipFile(fmu_dir() / f"{name}.fmu") as z:
            names = set(z.namelist())
        for entry in ("modelDescription.xml", "documentation/index.html",
                      "binaries/linux64/<modelIdentifier>.so"):
            assert f"`{entry}`" in TEXT
            assert entry.replace("<modelIdentifier>", name) in names, f"{name}: {entry}"
        assert not any(n.startswith("resources/") for n in names), "the page says: no resources/"


@pytest.mark.parametrize("block", range(len(_code_blocks("python"))))
def test_python_examples_run(block, tmp_path):
    code = _code_blocks("python")[block]
    needed = set(re.findall(r"dist/(\w+)\.fmu", code))
    absent = needed - set(FMU_NAMES)
    if absent:
        pytest.skip(f"example {block} needs {sorted(absent)}, not on this branch")
    code = code.replace("dist/", f"{fmu_dir()}/")
    # Its own process: fmpy's logger proxy and the FMUs' extraction stay out of this one.
    # The examples that use the repository's cosim package put "fmu-pack" (relative to the
    # checkout's root, where the page runs them) on sys.path; here it is given absolute.
    env = {**os.environ, "PYTHONPATH": str(ROOT / "fmu-pack")}
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip(), "the example prints its result"
    # The examples that state a comparison print it; it must hold.
    assert "False" not in r.stdout, r.stdout
    if "in both:" in code:
        assert "in both: True" in r.stdout, r.stdout
