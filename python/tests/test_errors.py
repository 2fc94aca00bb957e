"""Errors: ValueError for a bad scenario (naming the key), OSError for files, Ctrl-C."""

import os
import signal
import threading

import pytest

import forcelattice as fl
from conftest import SCENARIOS

WEDGE = SCENARIOS / "poured_wedge.json"


def test_a_bad_value_is_a_value_error_naming_the_key():
    with pytest.raises(ValueError) as e:
        fl.run(WEDGE, set={"rule.theta_left_deg": 95})
    assert isinstance(e.value, fl.ScenarioError)
    assert "rule.theta_left_deg" in str(e.value)


def test_an_unknown_key_and_a_bad_override_name_the_key():
    with pytest.raises(fl.ScenarioError, match="lattice.nope"):
        fl.run(WEDGE, set={"lattice.nope.deeper": 1})
    with pytest.raises(fl.ScenarioError, match="layerz"):
        fl.run({"lattice": {"kind": "slab", "width": 11, "layerz": 5}, "rule": {"kind": "symmetric", "theta_deg": 30}})
    with pytest.raises(fl.ScenarioError, match="not JSON"):
        fl.run(WEDGE, set={"lattice.layers": float("nan")})


def test_a_3d_scenario_says_it_runs_from_the_command_line():
    cone = SCENARIOS / "cones" / "sieved_cone.json"
    for call in (fl.run, fl.validate, fl.theory):
        with pytest.raises(fl.ScenarioError, match="command line") as e:
            call(cone)
        assert "lattice.kind" in str(e.value) and "cone" in str(e.value)
    import json

    with pytest.raises(fl.ScenarioError, match="command line"):
        fl.run(json.loads(cone.read_text()))


def test_shards_of_a_deterministic_rule_and_empty_shards_are_refused():
    with pytest.raises(fl.ScenarioError, match="deterministic"):
        fl.run(WEDGE, set={"lattice.layers": 200}, shard=(0, 2))
    with pytest.raises(fl.ScenarioError, match="no realisations"):
        fl.run(SCENARIOS / "noisy_three_neighbour.json", set={"samples": 1}, shard=(0, 3))
    with pytest.raises(fl.ScenarioError, match="0 <= k < n"):
        fl.run(SCENARIOS / "noisy_three_neighbour.json", shard=(3, 3))


def test_files_are_os_errors():
    with pytest.raises(OSError) as e:
        fl.run(SCENARIOS / "does_not_exist.json")
    assert isinstance(e.value, fl.FileError) and "does_not_exist.json" in str(e.value)
    with pytest.raises(OSError):
        fl.merge(["/nonexistent/shard"])


def test_tension_forbid_is_a_run_error():
    sc = {
        "lattice": {"kind": "slab", "width": 41, "layers": 30, "sides": "periodic"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "load": {"point_loads": [{"x": 0, "layer": 4, "fx": 20, "fz": 1}]},
        "tension": "forbid",
    }
    with pytest.raises(fl.RunError, match="forbid"):
        fl.run(sc)


def _interrupt_soon(seconds):
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_ctrl_c_stops_an_ensemble_and_the_next_run_works():
    # about a minute of realisations on one thread: interrupted after 0.5 s
    t = _interrupt_soon(0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            fl.run(SCENARIOS / "noisy_three_neighbour.json", set={"samples": 60000}, threads=1)
    finally:
        t.cancel()
    r = fl.run(SCENARIOS / "noisy_three_neighbour.json", set={"samples": 16}, threads=1)
    assert r.samples == 16


def test_ctrl_c_stops_a_long_deterministic_propagation():
    # 2e9 grain updates (seconds to a minute); the engine polls the stop flag every 32 layers
    sc = {
        "lattice": {"kind": "slab", "width": 2001, "layers": 1000000, "sides": "periodic"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
    }
    t = _interrupt_soon(0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            fl.run(sc, threads=1)
    finally:
        t.cancel()
