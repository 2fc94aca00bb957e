"""Shared helpers of the Python tests: the repository, the CLI binary, result.json comparison."""

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"

# the timing block: the only part of result.json that depends on the wall clock
_TIMING = re.compile(r'\n  "timing": \{[^}]*\},')


def cli_binary() -> Path:
    """The command line that `cargo test --release` builds (tests/run_all.sh runs it before the
    Python tests); FORCELATTICE_BIN overrides."""
    exe = Path(os.environ.get("FORCELATTICE_BIN", ROOT / "target" / "release" / "forcelattice"))
    if not exe.is_file():
        pytest.fail(f"{exe} not found: run `cargo test --release` first (tests/run_all.sh does)")
    return exe


def cli(*args: str) -> str:
    """Run the CLI; its stdout (a failure fails the test with its stderr)."""
    p = subprocess.run([str(cli_binary()), *args], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, f"forcelattice {' '.join(args)} failed:\n{p.stderr}"
    return p.stdout


def split_timing(text: str):
    """(result.json without its timing block, the timing block parsed)."""
    m = _TIMING.search(text)
    assert m, "result.json has no timing block"
    timing = json.loads(m.group(0).strip().rstrip(",").split(":", 1)[1])
    return text[: m.start()] + text[m.end():], timing


def assert_same_result(a: str, b: str, same_threads: bool = True) -> None:
    """Two result.json texts equal byte for byte apart from the wall-clock timing (seconds,
    updates per second); the grain updates agree, and the threads when `same_threads`."""
    ta, tim_a = split_timing(a)
    tb, tim_b = split_timing(b)
    assert ta == tb
    assert tim_a["grain_updates"] == tim_b["grain_updates"]
    if same_threads:
        assert tim_a["threads"] == tim_b["threads"]
