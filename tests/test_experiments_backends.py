"""Serial, process-pool and Ray backends give identical results."""

import csv
import os
from pathlib import Path

import pytest

import myomorph
from myomorph.experiments import run_spec

SRC = str(Path(myomorph.__file__).resolve().parents[1])
SPEC = """
name = "backends"
learner = "toy-cmaes"
seeds = [1, 2]
[base]
dim = 3
generations = 6
[grid]
function = ["sphere", "rosenbrock"]
"""


def snapshot(sweep):
    out = {}
    for run in sweep.runs:
        with open(run.dir / "metrics.csv", newline="") as f:
            rows = [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]
        out[run.run_id] = ((run.dir / "result.json").read_text(), rows)
    return out


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "backends.toml"
    path.write_text(SPEC)
    return path


@pytest.fixture(scope="module")
def serial(spec, tmp_path_factory):
    res = run_spec(spec, tmp_path_factory.mktemp("serial"), backend="serial", log=None)
    assert res.ok
    return snapshot(res)


def test_process_pool_equals_serial(spec, serial, tmp_path):
    res = run_spec(spec, tmp_path, backend="process", workers=2, log=None)
    assert res.ok and snapshot(res) == serial and len(serial) == 4


@pytest.fixture
def ray_cluster():
    ray = pytest.importorskip("ray")
    pythonpath = SRC + os.pathsep + os.environ.get("PYTHONPATH", "")
    ray.init(
        num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": {"PYTHONPATH": pythonpath}}
    )
    yield ray
    ray.shutdown()


def test_ray_equals_serial(spec, serial, tmp_path, ray_cluster):
    res = run_spec(spec, tmp_path, backend="ray", log=None)
    assert res.ok and snapshot(res) == serial
    assert ray_cluster.is_initialized()  # a cluster the caller started is left running


def test_ray_backend_starts_and_stops_its_own_cluster(spec, serial, tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    monkeypatch.setenv("PYTHONPATH", SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = run_spec(spec, tmp_path, backend="ray", workers=2, log=None)
    assert res.ok and snapshot(res) == serial
    assert not ray.is_initialized()


def test_an_unreachable_ray_address_fails_fast_with_a_message(tmp_path, capsys):
    import time

    from myomorph.experiments.backends import BackendError, check_reachable
    from myomorph.experiments.cli import main

    start = time.monotonic()
    with pytest.raises(BackendError, match="127.0.0.1:1"):
        check_reachable("127.0.0.1:1", timeout=2.0)  # a closed port on loopback refuses at once
    with pytest.raises(BackendError, match="host:port"):
        check_reachable("nowhere")
    code = main(["run", "toy", "--out", str(tmp_path), "--backend", "ray", "--address", "127.0.0.1:1"])
    assert code == 2 and "no Ray cluster answers" in capsys.readouterr().err
    assert time.monotonic() - start < 30
