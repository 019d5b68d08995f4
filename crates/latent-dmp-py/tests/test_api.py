"""Every entry of the Python API on the punches and on small synthetic demonstrations."""

from __future__ import annotations

import _thread
import json
import re
import threading
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import latent_dmp
from conftest import AMC, ASF, NEW_JAB, toy_demos


def test_readers_give_the_punches(punches: latent_dmp.Demonstrations) -> None:
    assert len(punches) == 3
    assert punches.body == "asf"
    assert len(punches.channel_names) == 59
    assert all(d.shape == (33, 59) and d.dtype == np.float64 for d in punches)
    assert punches[-1].shape == (33, 59)
    assert punches.labels[0] == "13_17.amc 2578:2647"
    # 70 recorded frames at 120 fps
    assert punches.durations[0] == pytest.approx(69 / 120)
    raw, names = latent_dmp.read_amc(ASF, AMC, ["348:405"], every=1)
    assert len(raw) == 1 and raw[0].shape == (58, 59) and names == punches.channel_names
    with pytest.raises(IndexError):
        punches[3]


def test_model_properties(model: latent_dmp.Model) -> None:
    assert model.n_demos == 3
    assert model.latent_dim == 2
    assert model.method == "ss-gplvm"
    assert len(model.channel_names) == 59
    assert model.latent_points.shape == (99, 2)
    report = model.fit_report
    assert set(report) == {"stop_reason", "iterations", "objective", "collapsed"}
    assert report["iterations"] == 500 and report["collapsed"] is False
    assert np.isfinite(report["objective"])
    heights = [h for h in model.task_values if isinstance(h, float)]
    assert len(heights) == 3 and heights[0] > heights[2]
    assert "ss-gplvm" in repr(model)


def test_generate_modes(model: latent_dmp.Model, punches: latent_dmp.Demonstrations) -> None:
    mid = model.generate(between=(0, 2), at=0.5)
    assert mid.shape == (33, 59) and mid.dtype == np.float64 and mid.flags["C_CONTIGUOUS"]
    # the default pair is the first and the last demonstration
    assert np.array_equal(model.generate(at=0.5), mid)
    many = model.generate(at=[0.0, 0.5, 1.0], n=40)
    assert many.shape == (3, 40, 59)
    assert np.array_equal(many[1], model.generate(at=0.5, n=40))
    assert np.array_equal(model.generate(at=np.array([0.5]))[0], mid)
    r = model.resolve(between=(0, 2), at=0.5)
    assert r["z0"].shape == (2,) and r["goal"].shape == (2,)
    explicit = model.generate(z0=r["z0"], goal=list(r["goal"]))
    assert np.array_equal(explicit, mid)
    # tau changes the duration, not the sampled poses
    assert np.array_equal(model.generate(at=0.5, tau=2.0), mid)
    assert model.resolve(at=0.5, tau=2.0)["duration"] == pytest.approx(r["duration"] / 2)
    stacked = model.resolve(at=[0.0, 1.0])
    assert stacked["z0"].shape == (2, 2) and stacked["duration"].shape == (2,)
    # task: a movement whose measured peak height is the demonstrated height
    h = model.task_values[1]
    assert isinstance(h, float)
    y, info = model.generate(task=h, return_info=True)
    assert y.shape == (33, 59) and isinstance(info, dict)
    assert info["requested_task"] == h and abs(info["task_value"] - h) < 1e-6
    assert info["task_error"] == abs(info["task_value"] - h)
    rt = model.resolve(task=h)
    assert np.array_equal(rt["z0"], info["z0"]) and np.array_equal(rt["goal"], info["goal"])
    assert rt["duration"] == info["duration"] and info["frame_time"] == info["duration"] / 32
    # poses: the start and goal projected into the latent space
    first, last = punches[0][0], punches[0][-1]
    from_poses = model.generate(start_pose=first, goal_pose=last)
    z = model.project(np.vstack([first, last]))
    assert np.array_equal(from_poses, model.generate(z0=z[0], goal=z[1]))
    assert model.generate(at=1.5, extrapolate=True).shape == (33, 59)


def test_project_and_map(model: latent_dmp.Model, punches: latent_dmp.Demonstrations) -> None:
    z = model.project(punches[0])
    assert z.shape == (33, 2)
    # projecting a training pose lands near its latent point
    assert np.linalg.norm(z[0] - model.latent_points[0]) < 0.5
    y = model.map(model.latent_points)
    assert y.shape == (99, 59)
    y2, var = model.map(model.latent_points[:5], return_var=True)
    assert np.array_equal(y2, y[:5])
    assert var is not None and var.shape == (5,) and np.all(var > 0)
    pca = latent_dmp.fit(toy_demos(), method="pca")
    _, none = pca.map(np.zeros((2, 2)), return_var=True)
    assert none is None
    assert pca.project(toy_demos()[0]).shape == (20, 2)


def test_fit_options_and_lists() -> None:
    demos = toy_demos(lengths=[20, 25, 18])
    m = latent_dmp.fit(demos, frames=16, iterations=30, latent_dim=3, seed=4)
    assert m.latent_points.shape == (48, 3) and m.fit_report["iterations"] <= 30
    # lists of lists and integer arrays are converted
    as_lists = [d.tolist() for d in toy_demos()]
    a = latent_dmp.fit(as_lists, method="gplvm", init="pca", iterations=20)
    b = latent_dmp.fit(toy_demos(), method="gplvm", init="pca", iterations=20)
    assert a.to_json() == b.to_json()
    ints = [np.arange(40).reshape(20, 2) * (s + 1) for s in range(2)]
    assert latent_dmp.fit(ints, method="pca").channel_names == ["q0", "q1"]
    assert latent_dmp.fit(toy_demos(), method="ukr", iterations=10).method == "ukr"
    assert latent_dmp.fit(toy_demos(), method="joint").latent_dim == 3
    assert latent_dmp.fit(toy_demos(), template="arc-shallow", sigma2=1e-5, iterations=10).n_demos == 3
    # the DMP's learning parameters, as `latent-dmp fit --derivatives fd7 --basis 15`
    d7 = latent_dmp.fit(toy_demos(), method="pca", derivatives="fd7", basis=15)
    dmp = json.loads(d7.to_json())["provenance"]["dmp"]
    assert dmp["n_basis"] == 15 and dmp["derivatives"] != json.loads(b.to_json())["provenance"]["dmp"]["derivatives"]
    assert not np.array_equal(d7.generate(at=0.5), latent_dmp.fit(toy_demos(), method="pca").generate(at=0.5))
    with pytest.raises(ValueError, match="unknown derivative estimator"):
        latent_dmp.fit(toy_demos(), method="pca", derivatives="wiggle")
    with pytest.raises(ValueError, match="n_basis"):
        latent_dmp.fit(toy_demos(), method="pca", basis=0)
    # the task-aligned sequence prior needs one number per demonstration and is stored
    ta = latent_dmp.fit(toy_demos(), sequence_prior="task-aligned", task_values=[0.1, 0.2, 0.4], iterations=10)
    assert '"sequence_prior":"task-aligned"' in ta.to_json().replace(" ", "")
    assert ta.to_json() != latent_dmp.fit(toy_demos(), task_values=[0.1, 0.2, 0.4], iterations=10).to_json()
    with pytest.raises(ValueError, match="one number per demonstration"):
        latent_dmp.fit(toy_demos(), sequence_prior="task-aligned", task_values=[[0.1, 0.0]] * 3, iterations=10)
    with pytest.raises(ValueError, match="unknown sequence prior"):
        latent_dmp.fit(toy_demos(), sequence_prior="x", iterations=10)  # type: ignore[arg-type]
    # registration in time before the fit, as `latent-dmp fit --register`
    ps = latent_dmp.fit(toy_demos(), method="pca", register="peak-speed")
    assert json.loads(ps.to_json())["provenance"]["registration"] == "peak-speed"
    assert json.loads(d7.to_json())["provenance"]["registration"] == "none"
    with pytest.raises(ValueError, match="task function.s point"):
        latent_dmp.fit(toy_demos(), method="pca", register="extension")
    with pytest.raises(ValueError, match="unknown registration"):
        latent_dmp.fit(toy_demos(), method="pca", register="start")  # type: ignore[arg-type]
    # seeds: the same seed gives the same model, another seed another one (random init)
    r1 = latent_dmp.fit(toy_demos(), init="random", iterations=10, seed=1)
    r2 = latent_dmp.fit(toy_demos(), init="random", iterations=10, seed=1)
    r3 = latent_dmp.fit(toy_demos(), init="random", iterations=10, seed=2)
    assert r1.to_json() == r2.to_json() and r1.to_json() != r3.to_json()


def test_task_values() -> None:
    m = latent_dmp.fit(toy_demos(), task_values=[1.0, 2.0, 3.0], iterations=20)
    assert m.task_values == [1.0, 2.0, 3.0]
    r = m.resolve(task=2.5)
    a, b = m.resolve(between=(1, 2), at=0.5), r
    assert np.allclose(a["z0"], b["z0"], atol=1e-12)
    assert m.generate(task=1.0).shape == (20, 3)
    with pytest.raises(ValueError, match="outside the demonstrated range"):
        m.generate(task=5.0)
    ev = m.evaluate(toy_demos()[:1], task_values=[1.0])
    assert ev["new"][0]["task_value"] == 1.0 and ev["new"][0]["e_task_js"] is not None
    plain = latent_dmp.fit(toy_demos(), iterations=20)
    assert plain.task_values == [None, None, None]
    with pytest.raises(ValueError, match="no task-parameter regression"):
        plain.generate(task=1.0)


def test_vector_task_values() -> None:
    values = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    m = latent_dmp.fit(toy_demos(n=4), method="pca", task_values=values)
    assert m.task_values == [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    # at a demonstrated value: that demonstration's latent start and goal
    r = m.resolve(task=[0.0, 1.0])
    at = m.resolve(between=(2, 2), at=0.0)
    assert np.allclose(r["z0"], at["z0"], atol=1e-12) and np.allclose(r["goal"], at["goal"], atol=1e-12)
    assert m.generate(task=np.array([0.5, 0.25])).shape == (20, 3)
    with pytest.raises(ValueError, match="expected 2, found 1"):
        m.generate(task=0.5)
    with pytest.raises(ValueError, match="outside the demonstrated range"):
        m.generate(task=[2.0, 0.0])
    # lists of lists work too, and the model file keeps the vectors
    m2 = latent_dmp.fit(toy_demos(n=4), method="pca", task_values=values.tolist())
    assert m2.to_json() == m.to_json()
    back = latent_dmp.Model.from_json(m.to_json())
    assert np.array_equal(back.generate(task=[0.5, 0.25]), m.generate(task=[0.5, 0.25]))
    ev = m.evaluate(toy_demos(n=1), task_values=[[0.2, 0.3]])
    assert ev["new"][0]["task_value"] == [0.2, 0.3]
    with pytest.raises(ValueError, match="m \\+ 1"):
        latent_dmp.fit(toy_demos(n=3), method="pca", task_values=[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    with pytest.raises(ValueError, match="components"):
        latent_dmp.fit(toy_demos(n=3), method="pca", task_values=[[0.0, 0.0], [1.0], [2.0, 2.0]])
    s = m.stepper(task=[0.5, 0.5])
    s.set_goal(task=[1.0, 1.0])
    assert s.step(0.01)["positions"].shape == (3,)


def test_task_function() -> None:
    # KUKA LWR 4+ joint trajectories: the task is the flange position at the last pose
    u = np.linspace(0.0, 1.0, 25)[:, None]
    demos = [u * np.array([0.2 * s, 0.5, 0.1 * s, -0.8, 0.3, 0.4 - 0.1 * s, 0.0]) for s in range(4)]
    m = latent_dmp.fit(demos, method="pca", latent_dim=7, task_function="lwr-final-flange")
    values = m.task_values
    assert all(isinstance(v, list) and len(v) == 3 for v in values)
    with pytest.raises(ValueError, match="unknown task function 'x'"):
        latent_dmp.fit(demos, method="pca", task_function="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="not both"):
        latent_dmp.fit(demos, method="pca", task_function="lwr-final-flange", task_values=[0.0] * 4)
    with pytest.raises(ValueError, match="expected 7, found 3"):
        latent_dmp.fit(toy_demos(), method="pca", task_function="lwr-final-flange")


def test_evaluate(model: latent_dmp.Model) -> None:
    own = model.evaluate()
    assert set(own) == {"e_r", "e_m_ls", "e_m_js", "new"} and own["new"] == []
    assert set(own["e_m_js"]) >= {"mean", "std", "median"}
    new, _ = latent_dmp.read_amc(ASF, AMC, [NEW_JAB])
    ev = model.evaluate(new, fit_iterations=5)
    row = ev["new"][0]
    assert row["segment"] == "3449:3525" and row["frames"] == 39
    assert row["projection"] == "gplvm-projection"
    assert row["point_rmse_cm"] is not None and row["e_m_js"] > 0
    # plain arrays are evaluated too (no body: no hand errors)
    ev2 = model.evaluate([new[0]], fit_iterations=5)
    assert ev2["new"][0]["e_m_js"] == row["e_m_js"]


def test_save_load_and_json(model: latent_dmp.Model, tmp_path: Path) -> None:
    p = tmp_path / "m.json"
    model.save(p)
    back = latent_dmp.load(str(p))
    assert back.to_json() == model.to_json()
    assert np.array_equal(back.generate(at=0.5), model.generate(at=0.5))
    assert latent_dmp.Model.from_json(model.to_json()).to_json() == model.to_json()


def test_writers_and_file_readers(model: latent_dmp.Model, tmp_path: Path) -> None:
    mid = model.generate(between=(0, 2), at=0.5)
    model.write(tmp_path / "mid.csv", mid)
    y, names = latent_dmp.read_csv(tmp_path / "mid.csv")
    assert names == model.channel_names and np.allclose(y, mid, rtol=1e-12, atol=1e-15)
    model.write(tmp_path / "mid.npy", mid)
    assert np.array_equal(latent_dmp.read_npy(tmp_path / "mid.npy"), mid)
    assert np.array_equal(np.load(tmp_path / "mid.npy"), mid)
    model.write_amc(tmp_path / "mid.amc", mid)
    assert (tmp_path / "mid.amc").read_text().count("\nlradius") == 33
    model.write_bvh(tmp_path / "mid.bvh", mid, frame_time=0.02)
    text = (tmp_path / "mid.bvh").read_text()
    assert "Frames: 33" in text and "Frame Time: 0.02" in text
    # the written BVH reads back as demonstrations of a BVH body
    bvh, bnames = latent_dmp.read_bvh(tmp_path / "mid.bvh", [(1, 33)], every=1)
    assert bvh.body == "bvh" and bvh[0].shape[0] == 33 and len(bnames) == bvh[0].shape[1]
    m2 = latent_dmp.fit(bvh, method="pca")
    m2.write_bvh(tmp_path / "again.bvh", m2.generate(at=0.0))
    assert "Frames: 33" in (tmp_path / "again.bvh").read_text()


def test_fits_release_the_gil() -> None:
    """Fits in threads run and give the serial results (the GIL is released inside)."""
    demos = toy_demos()
    serial = [latent_dmp.fit(demos, sigma2=s, iterations=40).to_json() for s in (1e-3, 1e-4)]
    out: dict[float, str] = {}

    def work(s: float) -> None:
        out[s] = latent_dmp.fit(demos, sigma2=s, iterations=40).to_json()

    threads = [threading.Thread(target=work, args=(s,)) for s in (1e-3, 1e-4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [out[1e-3], out[1e-4]] == serial


def test_stepper(model: latent_dmp.Model) -> None:
    """Stepping at the generator's frame time reproduces generate; goal and tau changes,
    limits and bad input."""
    mid = model.generate(between=(0, 2), at=0.5)
    # in the DMP's own timing: the default limits slow the fast frames of this
    # interpolated punch (tests/speed_envelope.rs)
    s = model.stepper(between=(0, 2), at=0.5, speed_limit="off", acceleration_limit="off")
    assert s.acceleration_excess is None
    assert s.time == 0.0 and not s.done
    assert np.allclose(s.positions, mid[0], atol=1e-9)
    # 16 steps of about 1 ms per frame
    dt = s.duration / (len(mid) - 1) / 16
    rows = [s.positions]
    while len(rows) < len(mid):
        for _ in range(16):
            cmd = s.step(dt)
        rows.append(cmd["positions"])
    assert set(cmd) == {"time", "phase", "phase_rate", "tracking_error", "positions", "velocities",
                        "latent", "latent_velocity", "position_clamped", "velocity_clamped", "clamped",
                        "speed_scale"}
    assert cmd["velocities"].shape == (59,) and cmd["latent"].shape == (2,)
    assert cmd["speed_scale"] == 1.0
    # RK4 at 1 ms against the generator's own integration (radians; 2.7e-6 measured, against
    # 1.2e-3 with one step per frame)
    assert np.max(np.abs(np.array(rows) - mid)) < 1e-5
    # by default the slowing is planned within the demonstrated speeds and accelerations
    planned = model.stepper(between=(0, 2), at=0.5)
    excess = planned.acceleration_excess
    assert excess is not None and 0.0 < excess <= 1.02
    first = planned.step(0.001)
    assert 0.0 < first["speed_scale"] <= 1.0
    with pytest.raises(ValueError, match="acceleration_limit"):
        model.stepper(at=0.5, acceleration_limit=-1.0)
    # a measured pose far from the command slows the phase
    slow = model.stepper(at=0.5, phase_stop_gain=100.0)
    c = slow.step(0.001, measured=mid[0] + 0.5)
    assert c["phase_rate"] < 1.0 and c["tracking_error"] > 0
    # limits clamp
    lim = model.stepper(at=0.5, max_velocity=np.full(59, 1e-3))
    for _ in range(20):
        c = lim.step(0.005)
    assert c["clamped"] > 0 and np.all(np.abs(c["velocities"]) <= 1e-3 + 1e-12)
    s.set_goal(task=model.task_values[0])
    s.set_goal(goal=model.resolve(at=0.0)["goal"])
    s.set_tau(2.0)
    assert s.tau == 2.0
    with pytest.raises(ValueError, match="dt"):
        s.step(0.0)
    with pytest.raises(ValueError, match="measured"):
        s.step(0.001, measured=np.zeros(3))
    with pytest.raises(ValueError, match="exactly one of"):
        s.set_goal()
    with pytest.raises(ValueError, match="one λ"):
        model.stepper(at=[0.1, 0.2])
    with pytest.raises(ValueError, match="unknown goal_switch"):
        model.stepper(at=0.5, goal_switch="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_g"):
        model.stepper(at=0.5, goal_switch=-1.0)


def test_stepper_clamped_is_a_count_of_joints(model: latent_dmp.Model) -> None:
    """cmd["clamped"] counts the joints the limits changed; the bool arrays say which."""
    free = model.stepper(at=0.5).step(0.005)
    assert free["clamped"] == 0 and not free["position_clamped"].any() and not free["velocity_clamped"].any()
    limit = np.full(59, 1e3)
    limit[[3, 7]] = 1e-4
    c = model.stepper(at=0.5, max_velocity=limit).step(0.005)
    assert c["velocity_clamped"].dtype == np.bool_ and c["velocity_clamped"].shape == (59,)
    which = c["position_clamped"] | c["velocity_clamped"]
    assert c["clamped"] == int(which.sum())
    assert set(np.flatnonzero(c["velocity_clamped"])) <= {3, 7} and c["clamped"] >= 1


def test_reprs(model: latent_dmp.Model, punches: latent_dmp.Demonstrations) -> None:
    s = model.stepper(between=(0, 2), at=0.5)
    assert repr(s).startswith("Stepper(time=0.000000, phase=") and "done=False, n_dims=59)" in repr(s)
    assert repr(model).startswith("Model(method='ss-gplvm', n_demos=3")
    assert repr(punches).startswith("Demonstrations(n=3, lengths=[33, 33, 33]")


def test_demonstrations_slice_iterate_stack(punches: latent_dmp.Demonstrations) -> None:
    two = punches[0:2]
    assert isinstance(two, latent_dmp.Demonstrations)
    assert len(two) == 2 and two.body == "asf" and two.labels == punches.labels[:2]
    assert two.channel_names == punches.channel_names
    assert np.array_equal(two[1], punches[1])
    back = punches[::-1]
    assert back.labels == punches.labels[::-1] and np.array_equal(back[0], punches[2])
    assert [d.shape for d in iter(two)] == [(33, 59), (33, 59)]
    y = punches.stack()
    assert y.shape == (3, 33, 59) and np.array_equal(y[2], punches[2])
    assert np.array_equal(np.asarray(punches), y)
    assert np.asarray(punches, dtype=np.float32).dtype == np.float32
    # a slice keeps the skeleton: the fit has the hand-height task values
    assert latent_dmp.fit(two, method="pca").task_values[0] is not None
    with pytest.raises(ValueError, match="invalid demonstrations = none: expected at least one"):
        punches[3:]
    with pytest.raises(TypeError, match="ints or slices, not str"):
        punches["a"]  # type: ignore[call-overload]
    ragged, _ = latent_dmp.read_amc(ASF, AMC, [(2578, 2647), (348, 405)])
    with pytest.raises(ValueError, match=r"different lengths \[35, 29\]: a 3-D stack needs one length"):
        ragged.stack()
    with pytest.raises(ValueError, match="different lengths"):
        np.asarray(ragged)


def test_fit_progress_callback_and_bar(capsys: pytest.CaptureFixture[str]) -> None:
    seen: list[tuple[int, int, float]] = []
    latent_dmp.fit(toy_demos(), iterations=7, progress=lambda i, n, f: seen.append((i, n, f)))
    assert [(i, n) for i, n, _ in seen] == [(k, 7) for k in range(1, 8)]
    assert all(np.isfinite(f) for _, _, f in seen)
    # not a terminal: no bar by default; progress=True draws one on stderr
    latent_dmp.fit(toy_demos(), iterations=7)
    assert capsys.readouterr().err == ""
    latent_dmp.fit(toy_demos(), iterations=7, progress=True)
    assert "7/7 iterations, objective" in capsys.readouterr().err
    # an exception of the callback stops the fit and propagates
    calls: list[int] = []

    def fail(i: int, n: int, f: float) -> None:
        calls.append(i)
        if i == 3:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        latent_dmp.fit(toy_demos(), iterations=50, progress=fail)
    assert calls == [1, 2, 3]
    with pytest.raises(ValueError, match="progress: expected None, True, False or a callable"):
        latent_dmp.fit(toy_demos(), iterations=7, progress="yes")  # type: ignore[arg-type]


def test_ctrl_c_stops_a_fit() -> None:
    """Ctrl-C during a fit raises KeyboardInterrupt at the next iteration and returns no
    model, with or without a progress callable."""
    demos = toy_demos(t=60)
    seen: list[int] = []

    def interrupt_at_5(i: int, n: int, f: float) -> None:
        seen.append(i)
        if i == 5:
            _thread.interrupt_main()

    model = None
    with pytest.raises(KeyboardInterrupt):
        model = latent_dmp.fit(demos, method="gplvm", init="random", iterations=100_000, progress=interrupt_at_5)
    assert model is None and seen == [1, 2, 3, 4, 5]
    # the default (no callable, not a terminal): a signal from another thread
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        model = latent_dmp.fit(demos, method="gplvm", init="random", iterations=100_000)
    assert model is None and time.monotonic() - start < 1.5


def test_large_full_gp_fit_warns_about_inducing() -> None:
    big = toy_demos(t=340)  # 1020 poses
    with pytest.warns(UserWarning, match=r"full GP of 1020 poses.*inducing=200"):
        # iterations=0 is refused after the warning, so the test fits nothing
        with pytest.raises(ValueError, match="invalid max_iterations = 0"):
            latent_dmp.fit(big, method="gplvm", iterations=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="invalid max_iterations = 0"):
            latent_dmp.fit(big, method="gplvm", iterations=0, inducing=50)
def test_resolve_is_what_generate_uses(model: latent_dmp.Model, punches: latent_dmp.Demonstrations) -> None:
    heights = sorted(h for h in model.task_values if isinstance(h, float))
    forms: list[dict[str, Any]] = [
        {"at": 0.3},
        {"at": 1.2, "between": (1, 2), "extrapolate": True},
        {"task": 0.05},
        {"task": 0.5 * (heights[0] + heights[1]), "tau": 1.7},
        {"hand_height": 0.06},
        {"task": heights[0] - 0.01, "extrapolate": True},
        {"z0": [0.1, -0.2], "goal": [0.4, 0.3], "duration": 0.45},
        {"start_pose": punches[1][0], "goal_pose": punches[2][-1]},
        {"z0": [0.1, -0.2], "goal_pose": punches[2][-1], "tau": 2.0},
    ]
    for kw in forms:
        r = model.resolve(**kw)
        y, info = model.generate(**kw, return_info=True)
        assert isinstance(info, dict)
        assert np.array_equal(r["z0"], info["z0"]) and np.array_equal(r["goal"], info["goal"]), kw
        assert r["duration"] == info["duration"], kw
        again = model.generate(z0=r["z0"], goal=r["goal"], duration=r["duration"])
        assert np.max(np.abs(again - y)) <= 1e-12, kw


def test_extrapolated_task_values_are_met_or_refused(model: latent_dmp.Model) -> None:
    heights = [h for h in model.task_values if isinstance(h, float)]
    top = max(heights)
    highest = model.generate(between=(0, 0), at=0.0)
    for h in [0.095, 0.1, 0.2, 5.0]:
        assert h > top
        try:
            y, info = model.generate(task=h, extrapolate=True, return_info=True, strict=True)
        except ValueError as e:
            # refused with the range the movements reach, which does not contain h
            msg = str(e)
            m = re.match(r"task value (\S+) cannot be reached: the model's movements reach (\S+) to (\S+) ", msg)
            assert m is not None, msg
            assert float(m.group(1)) == h and h > float(m.group(3)) + 0.01, msg
            continue
        assert isinstance(info, dict)
        assert abs(info["task_value"] - h) <= 0.01 and not np.array_equal(y, highest), (h, info)
    with pytest.raises(ValueError, match="cannot be reached"):
        model.generate(task=5.0, extrapolate=True)


def test_task_misses_warn_or_raise(model: latent_dmp.Model) -> None:
    # the plain task map (what older model files use) misses the requested heights
    d = json.loads(model.to_json())
    d["task"]["mode"] = "interpolated"
    plain = latent_dmp.Model.from_json(json.dumps(d))
    heights = sorted(h for h in model.task_values if isinstance(h, float))
    misses = 0
    for k in range(1, 10):
        h = heights[0] + (heights[-1] - heights[0]) * k / 10
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            y, info = plain.generate(task=h, return_info=True)
        assert isinstance(info, dict)
        missed = [w for w in caught if issubclass(w.category, latent_dmp.TaskMissWarning)]
        if info["task_error"] > 0.01:
            misses += 1
            assert len(missed) == 1
            text = str(missed[0].message)
            assert f"the requested {h}" in text and str(info["task_value"]) in text, text
            with pytest.raises(latent_dmp.TaskMissError, match=f"the requested {h}"):
                plain.generate(task=h, strict=True)
        else:
            assert not missed
            assert np.array_equal(plain.generate(task=h, strict=True), y)
    assert misses > 0
    assert issubclass(latent_dmp.TaskMissError, ValueError)
    # the calibrated model meets every request within 1 cm, strictly
    for k in range(1, 10):
        h = heights[0] + (heights[-1] - heights[0]) * k / 10
        model.generate(task=h, strict=True)


def test_hand_height_is_the_peak_wrist_height_task(model: latent_dmp.Model) -> None:
    assert np.array_equal(model.generate(hand_height=0.05), model.generate(task=0.05))
    toy = latent_dmp.fit(toy_demos(), task_values=[1.0, 2.0, 3.0], iterations=10)
    with pytest.raises(ValueError, match="hand_height is the peak wrist height"):
        toy.generate(hand_height=2.0)
    y, info = toy.generate(task=2.0, return_info=True)
    # given task values are not measured
    assert isinstance(info, dict) and info["task_value"] is None and info["task_error"] is None


def test_goal_switch_and_formulation(model: latent_dmp.Model) -> None:
    # A mid-movement switch to the very low punch's goal: the default filter keeps the
    # commanded speed far below the earlier immediate Table I rescaling.
    goal = model.resolve(between=(2, 2), at=0.0)["goal"]
    # The DMP's own timing (both limits off): the switch rule alone decides the speed.
    peaks = {}
    for switch in (None, "filtered", 2.0, "keep", "rescale"):
        s = model.stepper(
            between=(0, 0), at=0.0, goal_switch=switch, speed_limit="off", acceleration_limit="off"
        )
        half = int(round(0.5 * s.duration / 0.001))
        peak = 0.0
        for i in range(half + 1500):
            if i == half:
                s.set_goal(goal=goal)
            peak = max(peak, float(np.max(np.abs(s.step(0.001)["velocities"]))))
        peaks[str(switch)] = peak
    assert peaks["None"] == peaks["filtered"] == peaks["2.0"]
    assert peaks["None"] < 0.2 * peaks["rescale"], peaks
    # The formulation is a fit option, recorded in the model file.
    demos = [np.column_stack([np.sin(a * np.linspace(0, 1, 15)), np.linspace(0, a, 15)])
             for a in (1.0, 1.5, 2.0)]
    h = latent_dmp.fit(demos, method="pca", latent_dim=2, formulation="hoffmann")
    assert json.loads(h.to_json())["dmp"]["params"]["formulation"] == "hoffmann"
    t = latent_dmp.fit(demos, method="pca", latent_dim=2)
    # Table I (the default) is written as before the option existed: without the field.
    assert "formulation" not in json.loads(t.to_json())["dmp"]["params"]
    assert latent_dmp.Model.from_json(h.to_json()).to_json() == h.to_json()
    with pytest.raises(ValueError, match="unknown DMP formulation"):
        latent_dmp.fit(demos, method="pca", formulation="pastor")  # type: ignore[arg-type]


def test_the_hand_is_the_peak_wrist_height_parameter() -> None:
    # the right-cross triple: read with hand="R", measured in the fit or named
    crosses = [(3343, 3411), (2590, 2681), (2055, 2149)]
    right, _ = latent_dmp.read_amc(ASF, AMC, crosses, frames=33, hand="R")
    left, _ = latent_dmp.read_amc(ASF, AMC, crosses, frames=33)
    measured = json.loads(latent_dmp.fit(right, method="pca").to_json())
    named = json.loads(
        latent_dmp.fit(right, method="pca", task_function="peak-wrist-height").to_json()
    )
    by_left = json.loads(latent_dmp.fit(left, method="pca").to_json())
    for m in (measured, named):
        assert m["task"]["function"] == {"peak-wrist-height": {"hand": "R"}}
        assert "hand" not in m
    assert by_left["task"]["function"] == {"peak-wrist-height": {"hand": "L"}}
    heights = [d["task_value"] for d in measured["demos"]]
    assert heights == pytest.approx([d["task_value"] for d in named["demos"]], abs=1e-12)
    assert heights != pytest.approx([d["task_value"] for d in by_left["demos"]], abs=1e-3)
