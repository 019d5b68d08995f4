"""Model.improve: presets and Python costs, the improved model through save/load and pickle,
the same learning curve as ``latent-dmp improve``, the GP predictive variance a cost receives
and the presets' stay-natural term, and the errors of bad input."""

from __future__ import annotations

import json
import pickle
import signal
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

import latent_dmp

T = 25
FINALS = [
    [0.0, 0.5, 0.0, -0.8, 0.3, 0.4, 0.0],
    [0.3, 0.6, 0.1, -0.9, 0.2, 0.3, 0.0],
    [-0.2, 0.4, 0.2, -0.7, 0.4, 0.5, 0.0],
    [0.1, 0.8, -0.1, -1.1, 0.1, 0.2, 0.0],
]


def arm_demos() -> list[NDArray[np.float64]]:
    """Four LWR 4+ reaching movements from the zero pose, bent at mid-movement (the CLI
    tests' fixture)."""
    u = np.linspace(0.0, 1.0, T)[:, None]
    s = u * u * (3.0 - 2.0 * u)
    b = np.sin(np.pi * u)
    bend = np.array([(j % 3) - 1.0 for j in range(7)])[None, :]
    return [s * np.array(q)[None, :] + 0.2 * b * bend for q in FINALS]


@pytest.fixture(scope="module")
def arm() -> latent_dmp.Model:
    return latent_dmp.fit(arm_demos(), method="pca", latent_dim=2)


@pytest.fixture(scope="module")
def gp_arm() -> latent_dmp.Model:
    """An SS-GPLVM of the arm movements (a short fit: the model has a predictive variance)."""
    return latent_dmp.fit(arm_demos(), latent_dim=2, iterations=30, seed=0)


def via_point(arm: latent_dmp.Model) -> NDArray[np.float64]:
    """5 cm (diagonally) from the flange at mid-movement of demonstration 0's movement."""
    q = arm.generate(between=(0, 0), at=0.0)
    p: NDArray[np.float64] = arm.task_points(q[T // 2 : T // 2 + 1])[0]
    out: NDArray[np.float64] = p + np.array([0.03, 0.03, -0.03])
    return out


def via_cost(arm: latent_dmp.Model, via: NDArray[np.float64], at: float) -> Any:
    """The via-point cost computed from what the rollout gives: the flange of the pose
    interpolated at ``at`` (the model's forward kinematics) and the joint accelerations."""

    def cost(r: dict[str, NDArray[np.float64]]) -> tuple[float, float]:
        q = r["joints"]
        x = at * (len(q) - 1)
        i = min(int(np.floor(x)), len(q) - 2)
        f = x - i
        pose = (1.0 - f) * q[i] + f * q[i + 1]
        d = float(np.linalg.norm(arm.task_points(pose[None, :])[0] - via))
        return d + 1e-4 * float(np.mean(r["joint_acc"] ** 2)), d

    return cost


def test_preset_improves_and_round_trips(arm: latent_dmp.Model, tmp_path: Path) -> None:
    via = via_point(arm)
    before = arm.to_json()
    improved, curve = arm.improve(
        "via-point", via=via, at=0.5, updates=8, rollouts_per_update=6, seed=2, exploration=0.02
    )
    assert arm.to_json() == before and arm.improvement is None  # a new model
    assert len(curve) == 9 and curve[-1]["rollouts"] == 48
    assert curve[0]["task_error"] == pytest.approx(0.03 * np.sqrt(3.0), abs=1e-9)
    assert curve[-1]["cost"] < curve[0]["cost"]
    info = improved.improvement
    assert info is not None and info["task"] == "via-point" and info["updates"] == 8
    y, gi = improved.generate(return_info=True)
    assert isinstance(gi, dict) and gi["movement"] == "improved"
    # the movement passes the via-point as the curve says
    d = np.linalg.norm(improved.task_points(y[T // 2 : T // 2 + 1])[0] - via)
    assert d == pytest.approx(curve[-1]["task_error"], abs=1e-9)
    # save/load and pickle give the same improved movement
    path = tmp_path / "improved.json"
    improved.save(path)
    again = latent_dmp.load(path)
    assert np.max(np.abs(again.generate() - y)) < 1e-12
    clone = pickle.loads(pickle.dumps(improved))
    assert np.max(np.abs(clone.generate() - y)) < 1e-12
    assert clone.improvement == info
    # base=True: the movement before the improvement
    base = improved.generate(base=True)
    assert np.max(np.abs(base - arm.generate(between=(0, 0), at=0.0))) < 1e-12
    with pytest.raises(ValueError, match="carries no improvement"):
        arm.generate(base=True)


def test_callable_gives_the_cli_preset_curve(arm: latent_dmp.Model, cli: Path, tmp_path: Path) -> None:
    via = via_point(arm)
    model = tmp_path / "arm.json"
    arm.save(model)
    curve_file = tmp_path / "curve.json"
    subprocess.run(
        [str(cli), "improve", "--model", str(model), "--task", "via-point", "--via",
         ",".join(repr(float(v)) for v in via), "--at", "0.5", "--updates", "6", "--rollouts",
         "6", "--seed", "3", "--out", str(tmp_path / "out.json"), "--curve", str(curve_file)],
        check=True, capture_output=True,
    )
    cli_curve = json.loads(curve_file.read_text())["curve"]
    _, curve = arm.improve(via_cost(arm, via, 0.5), updates=6, rollouts_per_update=6, seed=3)
    assert len(curve) == len(cli_curve) == 7
    for a, b in zip(curve, cli_curve):
        assert a["rollouts"] == b["rollouts"]
        assert a["cost"] == pytest.approx(b["cost"], rel=1e-9, abs=1e-12)
        assert a["task_error"] == pytest.approx(b["task_error"], rel=1e-9, abs=1e-12)


def test_the_rollout_carries_the_arrays(arm: latent_dmp.Model) -> None:
    seen: list[dict[str, NDArray[np.float64]]] = []

    def cost(r: dict[str, NDArray[np.float64]]) -> float:
        seen.append(r)
        return float(np.sum(r["joints"][-1] ** 2))

    arm.improve(cost, updates=1, rollouts_per_update=3)
    r = seen[0]
    assert r["joints"].shape == (T, 7) and r["latent"].shape == (T, 2)
    assert r["times"].shape == (T,) and r["joint_acc"].shape == (T, 7)
    assert r["task_points"].shape == (T, 3)
    assert np.max(np.abs(r["task_points"] - arm.task_points(r["joints"]))) == 0.0
    assert len(seen) == 3 + 1 + 1  # the mean and 3 rollouts, then the final mean


def test_the_cost_sees_the_gp_variance(gp_arm: latent_dmp.Model, arm: latent_dmp.Model) -> None:
    seen: list[tuple[NDArray[np.float64], Any]] = []

    def cost(r: dict[str, Any]) -> float:
        seen.append((r["latent"], r["variance"]))
        return float(np.sum(r["joints"][-1] ** 2) + 1e-3 * np.mean(r["variance"]))

    gp_arm.improve(cost, updates=2, rollouts_per_update=3)
    assert len(seen) == 2 * (3 + 1) + 1
    for z, var in seen:
        assert isinstance(var, np.ndarray) and var.shape == (T,) and var.dtype == np.float64
        assert np.all(var > 0.0)
        # the variance Model.map reports for the same latent path
        _, expected = gp_arm.map(z, return_var=True)
        assert expected is not None
        assert np.max(np.abs(var - expected)) <= 1e-12 * float(np.max(expected))
    # models without a predictive variance give None
    pca_seen: list[Any] = []

    def pca_cost(r: dict[str, Any]) -> float:
        pca_seen.append(r["variance"])
        return float(np.sum(r["joints"][-1] ** 2))

    arm.improve(pca_cost, updates=1, rollouts_per_update=2)
    assert pca_seen and all(v is None for v in pca_seen)


def test_variance_weight_adds_the_stay_natural_term(gp_arm: latent_dmp.Model) -> None:
    """The preset's cost with ``variance_weight=w`` is the plain one plus w times the mean
    variance along the latent path (checked on the initial mean, the same in both runs)."""
    via = via_point(gp_arm)
    first: list[NDArray[np.float64]] = []

    def record(r: dict[str, Any]) -> float:
        if not first:
            first.append(r["variance"])
        return 0.0

    gp_arm.improve(record, updates=1, rollouts_per_update=2)
    w = 0.7
    args: dict[str, Any] = {"via": via, "updates": 2, "rollouts_per_update": 4, "seed": 1}
    _, plain = gp_arm.improve("via-point", **args)
    improved, natural = gp_arm.improve("via-point", variance_weight=w, **args)
    assert natural[0]["task_error"] == pytest.approx(plain[0]["task_error"], rel=1e-12)
    expected = plain[0]["cost"] + w * float(np.mean(first[0]))
    assert natural[0]["cost"] == pytest.approx(expected, rel=1e-12)
    info = improved.improvement
    assert info is not None and info["cost"].endswith("+ 7e-1 · mean predictive variance")
    # a weight of 0 changes nothing
    _, zero = gp_arm.improve("via-point", variance_weight=0.0, **args)
    assert zero == plain


class Boom(Exception):
    pass


def test_cost_errors(arm: latent_dmp.Model) -> None:
    before = arm.to_json()

    def boom(r: dict[str, NDArray[np.float64]]) -> float:
        raise Boom("from the cost")

    with pytest.raises(Boom, match="from the cost"):
        arm.improve(boom, updates=2)
    calls = [0]

    def nan_later(r: dict[str, NDArray[np.float64]]) -> float:
        calls[0] += 1
        return float("nan") if calls[0] == 4 else 1.0

    with pytest.raises(ValueError, match="rollout 2 in update 0 is NaN"):
        arm.improve(nan_later, updates=2, rollouts_per_update=4)
    with pytest.raises(ValueError, match="the mean in update 0 is inf"):
        arm.improve(lambda r: float("inf"), updates=2)
    with pytest.raises(TypeError, match="the mean in update 0 returned str"):
        arm.improve(lambda r: "cheap", updates=2)  # type: ignore[arg-type, return-value]
    with pytest.raises(TypeError, match="expected a callable"):
        arm.improve(3.0, updates=2)  # type: ignore[arg-type]
    assert arm.to_json() == before


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"rollouts_per_update": 0}, "rollouts_per_update = 0"),
        ({"rollouts_per_update": -3}, "rollouts_per_update = -3"),
        ({"updates": 0}, "updates = 0"),
        ({"updates": -1}, "updates = -1"),
        ({"exploration": 0.0}, "exploration = 0"),
        ({"exploration": -1.0}, "exploration = -1"),
        ({"params": "weights,speed"}, 'unknown parameter selection "speed"'),
        ({"via": (2.0, 0.0, 0.3)}, "the arm reaches"),
        ({"via": (0.1, 0.2)}, "expected three coordinates"),
        ({"at": 1.5}, "= 1.5"),
        ({"variance_weight": -1.0}, r"variance_weight \(--variance-weight\) = -1"),
        ({"variance_weight": float("nan")}, "variance_weight.* = NaN"),
        ({"variance_weight": 0.5}, r"latent space \(pca\) has no predictive variance"),
    ],
)
def test_bad_input_names_the_value(arm: latent_dmp.Model, kwargs: dict[str, Any], message: str) -> None:
    args: dict[str, Any] = {"via": (0.3, 0.0, 1.0), "updates": 2}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        arm.improve("via-point", **args)


def test_unknown_preset_and_options(arm: latent_dmp.Model) -> None:
    with pytest.raises(ValueError, match='unknown task "juggle"'):
        arm.improve("juggle", via=(0.3, 0.0, 1.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="options of the preset costs"):
        arm.improve(lambda r: 0.0, via=(0.3, 0.0, 1.0))
    with pytest.raises(ValueError, match="variance_weight= are options of the preset costs"):
        arm.improve(lambda r: 0.0, variance_weight=0.1)


def test_ctrl_c_stops_between_updates(arm: latent_dmp.Model) -> None:
    seen: list[int] = []

    def progress(update: int, updates: int, cost: float) -> None:
        seen.append(update)
        if update == 2:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        arm.improve("via-point", via=via_point(arm), updates=50, progress=progress)
    assert seen == [1, 2]


def test_punch_target_on_the_punches(punches: latent_dmp.Demonstrations) -> None:
    model = latent_dmp.fit(punches, method="pca")
    improved, curve = model.improve("punch-target", updates=4, rollouts_per_update=6, progress=False)
    assert curve[0]["task_error"] > 0.04
    assert curve[-1]["task_error"] < curve[0]["task_error"]
    info = improved.improvement
    assert info is not None and info["cost"].startswith("point target: lwrist")
    with pytest.raises(ValueError, match="give target or margin, not both"):
        model.improve("punch-target", target=(0.1, 0.2, 0.3), margin=0.1)
