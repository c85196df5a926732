"""The uncertainty-margin analysis scripts of examples/ run as users run them: each finishes, writes its figure and
prints its finding, within a minute."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_at_least_three_examples():
    """examples/ holds the heat map, the scale-against-push and the Monte Carlo scripts (at least three)."""
    assert {"margin_heatmap.py", "scale_vs_push.py", "monte_carlo.py"} <= {p.name for p in SCRIPTS}


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_example_runs_and_writes_its_figure(script, tmp_path):
    """The script exits 0 within 60 s (a hang guard, not a speed test), writes <name>.png (a valid picture) and
    prints the path it wrote."""
    p = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True,
                       timeout=60, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    fig = tmp_path / f"{script.stem}.png"
    assert fig.is_file() and str(fig) in p.stdout
    with Image.open(fig) as im:
        im.verify()
