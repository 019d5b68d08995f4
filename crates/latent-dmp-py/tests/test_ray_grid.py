"""Ray as the scale-out path: examples/python/ray_grid.py's grid, fitted as Ray tasks on a
local Ray instance, equals the same fits run serially in this process, number for number.

Ray is not a dependency of latent-dmp; scripts/test.sh installs it into the test
environment and sets LATENT_DMP_REQUIRE_RAY=1, so there a missing Ray fails the test. Run
elsewhere without Ray, the test is skipped with that reason (shown by ``pytest -rs``).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from conftest import REPO

ITERATIONS = 100


def _ray() -> Any:
    try:
        ray = importlib.import_module("ray")
    except ImportError as e:  # pragma: no cover - depends on the environment
        if os.environ.get("LATENT_DMP_REQUIRE_RAY") == "1":
            raise AssertionError(f"Ray was installed for the suite but does not import: {e}") from e
        pytest.skip(f"Ray is not installed ({e}); scripts/test.sh installs it (pip install 'ray>=2.60')")
    return ray


def _example() -> ModuleType:
    path = REPO / "examples" / "python" / "ray_grid.py"
    spec = importlib.util.spec_from_file_location("ray_grid", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ray_grid_equals_serial_fits() -> None:
    ray = _ray()
    example = _example()
    cells = example.CELLS
    assert len(cells) == 16
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        models = example.fit_grid(cells, iterations=ITERATIONS)
    finally:
        ray.shutdown()
    serial = [example.fit_cell(s, t, iterations=ITERATIONS) for s, t in cells]
    assert len(models) == len(serial) == len(cells)
    for (s, t), a, b in zip(cells, models, serial):
        # the whole model file (every parameter, the fit report), then what it generates
        # and its Table II errors, number for number
        assert a.to_json() == b.to_json(), (s, t)
        assert np.array_equal(a.generate(at=0.5), b.generate(at=0.5)), (s, t)
        assert a.evaluate()["e_m_js"] == b.evaluate()["e_m_js"], (s, t)
    # the cells differ from one another: the grid is not one model sixteen times
    assert len({m.to_json() for m in models}) == len(cells)
