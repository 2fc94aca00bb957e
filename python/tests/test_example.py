"""examples/quickstart.py draws the README's hero plot (needs matplotlib)."""

import os
import subprocess
import sys

import pytest

from conftest import ROOT


def test_quickstart_draws_the_hero_plot(tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "hero.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "quickstart.py"), "--out", str(png)],
        capture_output=True, text=True, cwd=ROOT, env=env,
    )
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "L1" in p.stdout
