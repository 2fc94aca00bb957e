"""Same numbers as the command line: result.json byte for byte (apart from the wall-clock
timing), the same files from write(), ensembles identical for any thread count."""

import json
from pathlib import Path

import pytest

import forcelattice as fl
from conftest import SCENARIOS, assert_same_result, cli


def _cli_run(tmp_path: Path, scenario: Path, *args: str) -> Path:
    out = tmp_path / "cli"
    cli("run", str(scenario), "--out", str(out), *args)
    return out


@pytest.mark.parametrize(
    "scenario, sets",
    [
        ("poured_wedge.json", ["lattice.layers=240"]),
        ("response_trollope.json", ["lattice.layers=80", "output.profiles=[20,40]"]),
        ("trollope_wedge.json", ["lattice.layers=60", "output={\"profiles\": [30], \"row_forces\": [10, 59]}"]),
    ],
)
def test_deterministic_result_json_is_the_clis(tmp_path, scenario, sets):
    argv = [a for s in sets for a in ("--set", s)]
    out = _cli_run(tmp_path, SCENARIOS / scenario, *argv)
    r = fl.run(SCENARIOS / scenario, set=sets)
    assert_same_result(r.to_json(), (out / "result.json").read_text())


def test_ensemble_result_json_is_the_clis_for_any_thread_count(tmp_path):
    sc, sets = SCENARIOS / "noisy_three_neighbour.json", ["samples=300"]
    out = _cli_run(tmp_path, sc, "--set", sets[0], "--threads", "1")
    cli_json = (out / "result.json").read_text()
    one = fl.run(sc, set=sets, threads=1)
    two = fl.run(sc, set=sets, threads=2)
    assert_same_result(one.to_json(), cli_json)
    assert_same_result(two.to_json(), cli_json, same_threads=False)
    assert json.loads(two.to_json())["timing"]["threads"] == 2
    assert (one.base.sigma_zz == two.base.sigma_zz).all()
    assert (one.base.sigma_zz_stderr == two.base.sigma_zz_stderr).all()


def test_write_gives_the_clis_files(tmp_path):
    sc, sets = SCENARIOS / "poured_wedge.json", ["lattice.layers=200"]
    out = _cli_run(tmp_path, sc, "--set", sets[0])
    mine = tmp_path / "py"
    files = fl.run(sc, set=sets).write(mine)
    cli_names = sorted(p.name for p in out.iterdir())
    assert sorted(Path(f).name for f in files) == cli_names
    for name in cli_names:
        a, b = (mine / name).read_bytes(), (out / name).read_bytes()
        if name == "result.json":
            assert_same_result(a.decode(), b.decode())
        else:
            assert a == b, name  # .npy and .vti byte for byte, like the CSVs and SVGs


def test_shards_merge_to_one_run_from_python_and_with_the_cli(tmp_path):
    sc, sets = SCENARIOS / "noisy_three_neighbour.json", ["samples=240"]
    whole = fl.run(sc, set=sets, threads=2)
    shards = [fl.run(sc, set=sets, shard=(k, 3), threads=1) for k in range(3)]
    assert [s.ensemble.start for s in shards] == [0, 80, 160]
    merged = fl.merge(shards[::-1])  # any order
    assert_same_result(merged.to_json(), whole.to_json(), same_threads=False)
    # Python's shards written, merged by the CLI; the CLI's shards merged by Python
    dirs = []
    for k, s in enumerate(shards):
        dirs.append(tmp_path / f"s{k}")
        s.write(dirs[-1], plots=False)
    # the CLI's defaults (pictures on: a response's heat-map table is listed in result.json)
    cli("merge", *map(str, dirs), "--out", str(tmp_path / "m"))
    assert_same_result((tmp_path / "m" / "result.json").read_text(), merged.to_json())
    cli_dirs = []
    for k in range(3):
        cli_dirs.append(tmp_path / f"c{k}")
        cli("run", str(sc), "--set", sets[0], "--shard", f"{k}/3", "--out", str(cli_dirs[-1]), "--no-plots")
    assert_same_result(fl.merge(cli_dirs).to_json(), merged.to_json())
    # a missing shard is refused, naming the gap, unless allow_partial
    with pytest.raises(fl.ScenarioError, match="80..160"):
        fl.merge([shards[0], shards[2]])
    part = fl.merge([shards[0], shards[2]], allow_partial=True)
    assert part.samples == 160 and part.ensemble.partial_ranges.tolist() == [[0, 80], [160, 240]]
    assert part.summary.startswith("PARTIAL")
    with pytest.raises(fl.ScenarioError, match="deterministic"):
        fl.merge([fl.run(SCENARIOS / "poured_wedge.json", set={"lattice.layers": 200})])
