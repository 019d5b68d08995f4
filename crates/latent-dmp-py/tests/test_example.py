"""examples/python/punches.py runs and writes its BVH punch."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from conftest import REPO


def test_punches_example(tmp_path: Path) -> None:
    script = REPO / "examples" / "python" / "punches.py"
    res = subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    bvh = (tmp_path / "mid.bvh").read_text()
    assert bvh.startswith("HIERARCHY") and "Frames: 33" in bvh
    assert "e_m^JS" in res.stdout and "3449:3525" in res.stdout
