"""The cluster guide of fmu-pack/doc/nonlinear.md ("Running on a cluster") run as written: the
`dask scheduler` and two `dask worker` processes started with the command-line tools, on the
loopback address, each in a folder of its own without the checkout (the package reaches them
through PYTHONPATH, the guide's alternative to installing it: the scheduler needs it as well,
since it deserializes the task graph), then the guide's command with `--scheduler`, whose
table must equal the serial run's bit for bit."""

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("distributed")
sys.path.insert(0, str(ROOT / "fmu-pack"))
from nonlinear.store import load_table  # noqa: E402

DASK = Path(sys.executable).parent / "dask"
GUIDE = (ROOT / "fmu-pack" / "doc" / "nonlinear.md").read_text()
# A short sweep of the guide's command (its options, fewer points and periods).
SWEEP = ["bifurcation", "GearPair.fmu", "--parameter", "frequencyRatio", "--values", "0.5:1.5:4",
         "--initial", "x0,v0", "--period", "2*pi/frequencyRatio", "--transient", "30", "--samples", "5",
         "--direction", "both", "--down-from", "fresh", "--initial-states", "1.1,0;0.5,0.3;-1.5,0",
         "--no-progress"]


def _wait_for(path: Path, proc, what: str, timeout=120):
    t0 = time.monotonic()
    while not path.exists():
        if proc.poll() is not None:
            pytest.fail(f"{what} exited ({proc.returncode}): {proc.stderr.read()[-2000:]}")
        if time.monotonic() - t0 > timeout:
            pytest.fail(f"{what} did not start within {timeout} s")
        time.sleep(0.2)


def test_the_guide_names_the_scheduler_among_the_machines_to_install():
    # The scheduler unpickles the task graph: without the package it fails with "Error during
    # deserialization of the task graph", so the guide must say to install it there too.
    assert "the client, the scheduler and each worker" in " ".join(GUIDE.split())


@pytest.mark.skipif(not DASK.exists(), reason=f"{DASK} (the dask command-line tool) is not installed")
def test_a_sweep_through_dask_command_line_workers_equals_the_serial_one(fmus, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "fmu-pack")}
    procs = []
    try:
        sched_dir = tmp_path / "scheduler"
        sched_dir.mkdir()
        info = sched_dir / "scheduler.json"
        sched = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(info)],
                                 cwd=sched_dir, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 text=True)
        procs.append(sched)
        _wait_for(info, sched, "dask scheduler")
        import json

        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for k in range(2):
            d = tmp_path / f"worker{k}"
            d.mkdir()
            procs.append(subprocess.Popen([str(DASK), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                           "--no-dashboard", "--local-directory", str(d)],
                                          cwd=d, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                          text=True))
        # The client: a folder of its own holding the FMU, as on a machine without the checkout.
        client = tmp_path / "client"
        client.mkdir()
        (client / "GearPair.fmu").write_bytes(Path(fmus["GearPair"]).read_bytes())
        from distributed import Client

        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
        run = [sys.executable, "-m", "nonlinear", *SWEEP]
        p = subprocess.run(run + ["--scheduler", address, "--out", "cluster.csv"], cwd=client, env=env,
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
        p = subprocess.run(run + ["--out", "serial.csv"], cwd=client, env=env, capture_output=True, text=True,
                           timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
    cluster, serial = load_table(client / "cluster.csv"), load_table(client / "serial.csv")
    assert len(serial) > 0
    assert list(cluster.columns) == list(serial.columns)
    numeric = serial.select_dtypes("number").columns
    assert np.array_equal(cluster[numeric].to_numpy(), serial[numeric].to_numpy(), equal_nan=True)
