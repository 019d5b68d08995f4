"""Obstacles and moving task targets from Python: ``Model.generate(obstacles=...)`` is the
command line's ``generate --obstacle`` movement, the stepper takes and replaces obstacles,
bad obstacles are ``ValueError``s naming the field that leave the stepper unchanged, and a
task target moved while running is solved for once."""

from __future__ import annotations

import json
import subprocess
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import latent_dmp

from conftest import AMC, ASF, PUNCHES


@pytest.fixture(scope="module")
def small() -> latent_dmp.Model:
    demos, _ = latent_dmp.read_amc(ASF, AMC, PUNCHES, frames=33)
    return latent_dmp.fit(demos, seed=0, iterations=40)


def wrist_path(model: latent_dmp.Model) -> np.ndarray[Any, np.dtype[np.float64]]:
    """The uncoupled wrist path, from a coupled generation with an obstacle far away, in the
    DMP's own timing (the default speed envelope would slow the punch's fastest frames, so
    that its samples fall elsewhere on the path)."""
    _, info = model.generate(
        at=0.5,
        obstacles=[(50.0, 50.0, 50.0, 0.1)],
        return_info=True,
        speed_limit="off",
        acceleration_limit="off",
    )
    assert isinstance(info, dict)
    path: np.ndarray[Any, np.dtype[np.float64]] = info["task_path"]
    assert path.shape == (33, 3)
    return path


def test_generate_with_obstacles_is_the_command_lines_movement(
    small: latent_dmp.Model, cli: Path, tmp_path: Path
) -> None:
    c = wrist_path(small)[13]
    scene = {
        "obstacles": [{"centre": [float(v) for v in c], "radius": 0.03}],
        "avoidance": {"kind": "potential", "eta": 20.0},
        "influence": 0.15,
    }
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        y, info = small.generate(at=0.5, scene=scene, return_info=True)
    assert isinstance(info, dict)
    assert info["point"] == "lwrist"
    assert info["clear"] and info["clearance"] > 0.0
    # reported beside the slowing the demonstrated speeds and accelerations ask for
    assert info["acceleration_ratio"] > 0.0 and info["uncoupled_acceleration_ratio"] > 0.0
    assert 0.0 < info["speed_scale"] <= 1.0
    assert abs(info["uncoupled_clearance"] + 0.03) < 1e-4
    # a goal missed by more than 1 cm is said, as a CouplingMissWarning
    assert info["goal_reached"] == (info["goal_offset"] <= 0.01)
    misses = [str(w.message) for w in caught
              if issubclass(w.category, latent_dmp.CouplingMissWarning)]
    assert any("goal is not reached" in m for m in misses) == (not info["goal_reached"])
    # a movement the limits slow takes longer than asked, and says so
    slowed = info["duration"] > 1.01 * info["requested_duration"]
    assert any("instead of" in m for m in misses) == slowed
    dist = np.linalg.norm(info["task_path"] - c, axis=1) - 0.03
    assert abs(dist.min() - info["clearance"]) < 1e-12

    # the same as the command line's, bit for bit
    model_file = tmp_path / "m.json"
    small.save(model_file)
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(scene))
    out = tmp_path / "c.npy"
    res = subprocess.run(
        [str(cli), "generate", "--model", str(model_file), "--at", "0.5", "--scene",
         str(scene_file), "--json", "--out", str(out)],
        capture_output=True, text=True, check=True,
    )
    np.testing.assert_array_equal(np.load(out), y)
    cli_info = json.loads(res.stdout)["movements"][0]["coupling"]
    assert cli_info["clearance"] == info["clearance"]

    # rows as tuples or an (n, 4) array: the same obstacles
    row = (float(c[0]), float(c[1]), float(c[2]), 0.03)
    with warnings.catch_warnings():
        # whether the default avoidance term clears this sphere is the benchmark's question
        warnings.simplefilter("ignore", latent_dmp.CouplingMissWarning)
        a = small.generate(at=0.5, obstacles=[row])
        b = small.generate(at=0.5, obstacles=np.array([row]))
    np.testing.assert_array_equal(a, b)


def test_strict_refuses_a_coupled_movement_that_misses(small: latent_dmp.Model) -> None:
    c = wrist_path(small)[20]
    weak = {"obstacles": [], "avoidance": {"kind": "steering", "gamma": 1e-6, "beta": 1.0}}
    row = [(float(c[0]), float(c[1]), float(c[2]), 0.02)]
    with pytest.raises(latent_dmp.CouplingMissError, match="touches an obstacle"):
        small.generate(at=0.5, obstacles=row, scene=weak, strict=True)
    with pytest.warns(latent_dmp.CouplingMissWarning, match="touches an obstacle"):
        small.generate(at=0.5, obstacles=row, scene=weak)


def test_bad_obstacles_name_the_field(small: latent_dmp.Model) -> None:
    start = wrist_path(small)[0]
    with pytest.raises(ValueError, match="obstacle 0: invalid radius = NaN"):
        small.generate(at=0.5, obstacles=[(0.0, 1.0, 0.0, float("nan"))])
    with pytest.raises(ValueError, match="obstacle 1: invalid radius = -0.1"):
        small.generate(at=0.5, obstacles=[(0.0, 9.0, 0.0, 0.1), (0.0, 1.0, 0.0, -0.1)])
    with pytest.raises(ValueError, match="obstacles: expected rows"):
        small.generate(at=0.5, obstacles=[(0.0, 1.0, 0.0)])
    with pytest.raises(ValueError, match="contains the task point"):
        small.generate(at=0.5, obstacles=[(float(start[0]), float(start[1]), float(start[2]), 0.05)])
    with pytest.raises(ValueError, match="radius"):
        small.generate(at=0.5, scene={"obstacles": [{"centre": [0.0, 1.0, 0.0]}]})
    with pytest.raises(ValueError, match="tail"):
        small.generate(at=0.5, obstacles=[(0.0, 9.0, 0.0, 0.1)], point="tail")
    with pytest.raises(ValueError, match="acceleration_limit"):
        small.generate(at=0.5, obstacles=[(0.0, 9.0, 0.0, 0.1)], acceleration_limit=-1.0)
    unknown: Any = "fast"
    with pytest.raises(ValueError, match="acceleration_limit"):
        small.generate(at=0.5, obstacles=[(0.0, 9.0, 0.0, 0.1)], acceleration_limit=unknown)


def test_stepper_obstacles_and_bad_input_leave_it_unchanged(small: latent_dmp.Model) -> None:
    path = wrist_path(small)
    c = path[13]
    s = latent_dmp.Stepper(small, at=0.5, obstacles=[(float(c[0]), float(c[1]), float(c[2]), 0.03)])
    assert s.task_point is not None
    np.testing.assert_allclose(s.task_point, path[0], atol=1e-12)
    plain = small.stepper(at=0.5)
    assert plain.clearance is None and plain.task_point is None
    for _ in range(100):
        s.step(0.001)
    clearance = s.clearance
    assert clearance is not None and np.isfinite(clearance)
    before = (s.time, s.positions.copy())
    with pytest.raises(ValueError, match="radius"):
        s.set_obstacles([(0.0, 1.0, 0.0, -1.0)])
    here = s.task_point
    assert here is not None
    with pytest.raises(ValueError, match="contains the task point"):
        s.set_obstacles([(float(here[0]), float(here[1]), float(here[2]), 0.01)])
    assert (s.time, s.clearance) == (before[0], clearance)
    np.testing.assert_array_equal(s.positions, before[1])
    s.set_obstacles([])
    s.step(0.001)
    assert s.clearance == float("inf")


def test_a_moved_flange_target_is_solved_once() -> None:
    finals = np.array([
        [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
        [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
        [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
        [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
    ])
    u = np.linspace(0.0, 1.0, 25)[:, None]
    demos = [(u * u * (3.0 - 2.0 * u)) * q for q in finals]
    arm = latent_dmp.fit(demos, method="pca", latent_dim=4, task_function="lwr-final-flange")
    flanges = np.array(arm.task_values, dtype=float)
    target = 0.5 * (flanges[2] + flanges[3])
    s = arm.stepper(between=(0, 1), at=0.0)
    while s.time < 0.3 * s.duration:
        s.step(0.001)
    r = s.set_task_goal(target)
    assert r["miss"] <= 0.01
    # the default goal filter's gain, or a faster one of at most 4 times
    assert r["alpha_g"] in (2.0, 4.0, 8.0)
    np.testing.assert_allclose(r["predicted"], target, atol=0.01)
    # the movement to that goal ends at the target (measured by the model's task function)
    _, info = arm.generate(z0=np.zeros(4), goal=r["goal"], duration=5.0, return_info=True)
    assert isinstance(info, dict)
    np.testing.assert_allclose(info["task_value"], target, atol=0.01)
    t = s.time
    with pytest.raises(ValueError, match="task value components"):
        s.set_task_goal(0.1)
    assert s.time == t


def test_a_hand_height_the_rest_cannot_reach_is_refused(small: latent_dmp.Model) -> None:
    heights = [float(h) for h in small.task_values if isinstance(h, float)]
    high = small.stepper(between=(0, 2), at=0.0)
    while high.time < 0.3 * high.duration:
        high.step(0.001)
    t = high.time
    # the high punch cannot peak as low as the very low one after 30 % of the movement
    with pytest.raises(ValueError, match="not the requested"):
        high.set_task_goal(heights[2])
    with pytest.raises(ValueError, match="outside the demonstrated range"):
        high.set_task_goal(5.0)
    assert high.time == t
    high.step(0.001)
