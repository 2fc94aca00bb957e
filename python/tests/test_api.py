"""The API: run from a path or a dict, overrides, arrays, attribute access, theory, validate,
rules, write."""

import json
import threading
import time

import numpy as np
import pytest

import forcelattice as fl
from conftest import ROOT, SCENARIOS, assert_same_result

WEDGE = SCENARIOS / "poured_wedge.json"
SMALL = {"lattice.layers": 200}


@pytest.fixture(scope="module")
def wedge():
    return fl.run(WEDGE, set=SMALL)


def test_base_profile_is_numpy_and_conserves_the_load(wedge):
    b = wedge.base
    assert b is wedge["base"]
    assert b.sigma_zz is wedge["base"]["sigma_zz"]
    for k in ["x", "sigma_zz", "sigma_xz", "force_z", "force_x", "cell_width"]:
        a = b[k]
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == b.x.shape
    assert b.layer == 200 and wedge.lattice.layers == 200
    # every grain's weight reaches the base
    assert abs(b.force_z.sum() - wedge.total_load.fz) < 1e-12 * wedge.total_load.fz
    assert wedge.conservation.relative < 1e-12
    assert np.all(np.diff(b.x) > 0)
    # the dip: the poured pile's centre carries less than its peak
    centre = b.sigma_zz[np.argmin(np.abs(b.x))]
    assert centre < 0.6 * b.sigma_zz.max()


def test_theory_and_comparison_are_nested_dicts_of_arrays(wedge):
    t = wedge.theory.base_profile
    assert isinstance(t.sigma_zz, np.ndarray) and t.sigma_zz.shape == wedge.base.x.shape
    # the continuum solution is what the lattice is compared with: L1 of a few percent here
    c = wedge.base.cell_width  # each site's share of the cut
    l1 = (c * np.abs(wedge.base.sigma_zz - t.sigma_zz)).sum() / (c * np.abs(t.sigma_zz)).sum()
    assert l1 == pytest.approx(wedge.comparison.base.sigma_zz.l1_rel, rel=1e-6)
    assert l1 < 0.05
    assert isinstance(wedge.theory.osl.eta, float)
    # the stress field: one array per column, all of one length
    f = wedge.field
    assert f.sigma_zz.shape == f.x.shape == f.mobilised_deg.shape
    assert wedge.scenario["lattice"]["layers"] == 200  # plain JSON, reusable as a scenario


def test_dict_scenario_and_overrides_match_the_file(wedge):
    sc = json.loads(WEDGE.read_text())
    sc["lattice"]["layers"] = 200
    from_dict = fl.run(sc)
    assert_same_result(from_dict.to_json(), wedge.to_json())
    as_strings = fl.run(WEDGE, set=["lattice.layers=200"])
    assert_same_result(as_strings.to_json(), wedge.to_json())
    # a dict's overrides apply too; the scenario passed back in gives the same run
    again = fl.run(dict(wedge.scenario))
    assert_same_result(again.to_json(), wedge.to_json())


def test_to_json_is_result_json(wedge):
    doc = json.loads(wedge.to_json())
    assert sorted(doc) == sorted(wedge.keys())
    assert np.array_equal(np.array(doc["base"]["sigma_zz"]), wedge.base.sigma_zz)
    assert np.array_equal(np.array(doc["theory"]["base_profile"]["sigma_zz"]), wedge.theory.base_profile.sigma_zz)


def test_write_gives_the_files_and_refuses_to_overwrite(wedge, tmp_path):
    out = tmp_path / "w"
    files = wedge.write(out)
    names = {p.split("/")[-1] for p in files}
    assert {"result.json", "base.csv", "field.csv", "base.svg"} <= names
    assert (out / "result.json").read_text() == wedge.to_json()
    with pytest.raises(fl.FileError) as e:
        wedge.write(out)
    assert isinstance(e.value, OSError) and "result.json" in str(e.value)
    assert wedge.write(out, overwrite=True, plots=False)


def test_point_response_has_rays_and_a_heat_map():
    r = fl.run(SCENARIOS / "response_trollope.json", set={"lattice.layers": 100, "output.profiles": [25, 50]})
    assert [p.layer for p in r.profiles] == [25, 50]
    h = r.response
    assert h.sigma_zz.shape == (len(h.z), len(h.x))
    # Trollope's row force ends on the left wall: -(1-k) tan(theta)/(1+k)
    k, th = 0.5, np.radians(30)
    assert r.walls.left.fx == pytest.approx(-(1 - k) * np.tan(th) / (1 + k), rel=1e-12)


def test_theory_validate_rules():
    t = fl.theory(WEDGE, set=SMALL)
    r = fl.run(WEDGE, set=SMALL)
    assert np.array_equal(t.base_profile.sigma_zz, r.theory.base_profile.sigma_zz)
    v = fl.validate(WEDGE, set=SMALL)
    assert v.message.startswith(str(WEDGE)) and "valid" in v.message
    assert v.estimate.grains > 0 and v.refusal is None
    assert v.scenario["lattice"]["layers"] == 200
    big = fl.validate(WEDGE, set={"lattice.layers": 400000})
    assert big.refusal and "--force" in big.refusal
    with pytest.raises(fl.ScenarioError, match="run refused"):
        fl.run(WEDGE, set={"lattice.layers": 400000})
    rules = fl.rules()
    kinds = [r.kind for r in rules]
    assert {"symmetric", "asymmetric", "three_neighbour", "trollope", "q_model"} <= set(kinds)
    assert str(rules).startswith("Rules")
    assert all(r.params for r in rules)


def test_the_gil_is_released_while_the_lattice_runs():
    count = [0]
    stop = threading.Event()

    def tick():
        # needs the GIL for every increment; sleeping releases it
        while not stop.is_set():
            count[0] += 1
            time.sleep(0.0005)

    t = threading.Thread(target=tick)
    t.start()
    try:
        c0 = count[0]
        r = fl.run(SCENARIOS / "noisy_three_neighbour.json", set={"samples": 600}, threads=1)
        c1 = count[0]
    finally:
        stop.set()
        t.join()
    assert r.samples == 600
    # with the GIL held for the run, the other thread could not count at all meanwhile
    assert c1 - c0 > 20, (c0, c1)
