"""Bad inputs give ValueError (or OSError for files) with the library's message, never a
crash, and leave no file behind."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import latent_dmp
from conftest import toy_demos


@pytest.mark.parametrize(
    ("demos", "message"),
    [
        ([np.zeros(5)], r"demonstration 0: expected a 2-D array \(n_steps, n_dims\), found shape \[5\]"),
        ([np.zeros((5, 2, 2))], r"found shape \[5, 2, 2\]"),
        ([np.zeros((6, 2)), np.zeros((6, 3))], "demonstration 1 has 3 columns, expected 2"),
        ([np.full((6, 2), np.nan)], "demonstration 0 has a non-finite value at sample 0, column 0"),
        ([np.zeros((3, 2))], "at least 4 poses"),
        ([np.ones((6, 2), dtype=complex)], "complex"),
        ([[["a", "b"]] * 6], "could not convert string to float"),
        ([], "at least one"),
        ("demos.csv", "found a string"),
        (3, "expected a list of 2-D arrays"),
    ],
)
def test_bad_demonstrations(demos: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        latent_dmp.fit(demos, iterations=3)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("demos", "message"),
    [
        (np.zeros((3, 10, 4)), r"found one 3-D array of shape \(3, 10, 4\); .*list\(array\)"),
        (np.zeros((10, 4)), r"found one 2-D array of shape \(10, 4\); for one demonstration give \[array\]"),
    ],
)
def test_one_array_for_all_demonstrations(demos: object, message: str) -> None:
    """A single array is refused with its shape, not iterated into demonstrations."""
    with pytest.raises(ValueError, match=message):
        latent_dmp.fit(demos, iterations=3)  # type: ignore[arg-type]


def test_one_demonstration_for_the_sequence_prior() -> None:
    with pytest.raises(ValueError, match="simple sequence prior needs at least 2 demonstrations, found 1"):
        latent_dmp.fit(toy_demos(n=1), iterations=3)
    # without the sequence prior one demonstration is a model
    assert latent_dmp.fit(toy_demos(n=1), method="gplvm", iterations=3).n_demos == 1


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: latent_dmp.fit(toy_demos(), latent_dim=-1), "latent_dim"),
        (lambda: latent_dmp.fit(toy_demos(), iterations=-1), "iterations"),
        (lambda: latent_dmp.fit(toy_demos(), frames=-3), "frames"),
        (lambda: latent_dmp.fit(toy_demos(), seed=-1), "seed"),
        (lambda: latent_dmp.fit(toy_demos(), inducing=-5), "inducing"),
        (lambda: latent_dmp.fit(toy_demos(), basis=-1), "basis"),
        (lambda: latent_dmp.read_amc("a.asf", "b.amc", every=-1), "every"),
        (lambda: latent_dmp.read_amc("a.asf", "b.amc", frames=-2), "frames"),
        (lambda: latent_dmp.read_bvh("a.bvh", every=-1), "every"),
        (lambda: latent_dmp.read_bvh("a.bvh", frames=-2), "frames"),
    ],
)
def test_negative_sizes_name_the_parameter(call: Callable[[], object], name: str) -> None:
    with pytest.raises(ValueError, match=rf"invalid {name} = -\d+: expected a whole number ≥ 0"):
        call()


def test_negative_sizes_of_model_methods(small: latent_dmp.Model) -> None:
    with pytest.raises(ValueError, match="invalid n = -3: expected a whole number ≥ 0"):
        small.generate(at=0.5, n=-3)
    with pytest.raises(ValueError, match="invalid fit_iterations = -1: expected a whole number ≥ 0"):
        small.evaluate(fit_iterations=-1)


def test_nan_inside_a_demonstration() -> None:
    demos = toy_demos()
    demos[2][7, 1] = np.inf
    with pytest.raises(ValueError, match="demonstration 2 has a non-finite value at sample 7, column 1"):
        latent_dmp.fit(demos, iterations=3)


def test_unequal_lengths_without_frames() -> None:
    with pytest.raises(ValueError, match=r"different lengths \[20, 25, 18\].*frames=T"):
        latent_dmp.fit(toy_demos(lengths=[20, 25, 18]), iterations=3)
    # the plain GPLVM takes them
    assert latent_dmp.fit(toy_demos(lengths=[20, 25, 18]), method="gplvm", iterations=3).n_demos == 3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "foo"}, "unknown method 'foo'; expected one of: joint, pca"),
        ({"init": "bar"}, "unknown initialisation 'bar'"),
        ({"template": "zigzag"}, "unknown template 'zigzag'"),
        ({"sigma2": -1.0}, "invalid sigma2 = -1: expected a positive finite number"),
        ({"latent_dim": 0}, "invalid latent_dim = 0"),
        ({"frames": 2}, "invalid frames = 2"),
        ({"task_values": [1.0]}, "task values \\(one per demonstration\\): expected 3, found 1"),
        ({"task_values": [1.0, float("nan"), 2.0]}, "task value"),
        ({"task_values": [[1.0, 2.0], [1.0], [2.0, 3.0]]}, "task value components"),
        ({"task_values": [[1.0, 2.0]] * 3}, "m \\+ 1 distinct values"),
        ({"method": "pca", "inducing": 5}, "available for gplvm and ss-gplvm, not for pca"),
    ],
)
def test_bad_fit_options(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        latent_dmp.fit(toy_demos(), iterations=3, **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def small() -> latent_dmp.Model:
    return latent_dmp.fit(toy_demos(), iterations=20)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "give exactly one of"),
        ({"at": 0.5, "task": 1.0}, "give exactly one of"),
        ({"between": (0, 1)}, "give exactly one of"),
        ({"at": 1.5}, "outside \\[0, 1\\]; extrapolation must be asked for explicitly"),
        ({"at": float("nan")}, "invalid lambda = NaN"),
        ({"between": (0, 7), "at": 0.5}, "demonstration 7 does not exist; the model has 3"),
        ({"between": (-1, 2), "at": 0.5}, "between\\[0\\] = -1"),
        ({"z0": [0.0, 0.0]}, "a start needs a goal"),
        ({"z0": [0.0], "goal": [1.0, 1.0]}, "latent start z0: expected 2, found 1"),
        ({"z0": [0.0, float("nan")], "goal": [1.0, 1.0]}, "invalid latent coordinate = NaN"),
        ({"start_pose": [0.0, 1.0], "goal": [1.0, 1.0]}, "start pose: expected 3, found 2"),
        ({"at": 0.5, "tau": 0.0}, "invalid tau = 0"),
        ({"at": 0.5, "n": 1}, "invalid samples = 1: expected at least 2 output samples"),
        ({"at": [[0.1, 0.2]]}, "1-D vector"),
    ],
)
def test_bad_generate(small: latent_dmp.Model, kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        small.generate(**kwargs)  # type: ignore[call-overload]


def test_bad_project_map_evaluate(small: latent_dmp.Model) -> None:
    with pytest.raises(ValueError, match="poses to project \\(columns\\): expected 3, found 2"):
        small.project(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"invalid pose entry = NaN \(pose 1, channel 0\): expected a finite number"):
        small.project(np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="latent points \\(columns\\): expected 2, found 3"):
        small.map(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="pose dimension of the new demonstrations"):
        small.evaluate([np.zeros((10, 2))])
    with pytest.raises(ValueError, match="task_values are for new_demos"):
        small.evaluate(task_values=[1.0])


def test_files(small: latent_dmp.Model, tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.json: cannot read"):
        latent_dmp.load(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json: not a JSON model file"):
        latent_dmp.load(bad)
    bad.write_text('{"format_version": 99}')
    with pytest.raises(ValueError, match="model format_version 99"):
        latent_dmp.load(bad)
    with pytest.raises(ValueError, match="model: not a latent-dmp model: missing field `latent`"):
        latent_dmp.Model.from_json('{"format_version": 1}')
    with pytest.raises(OSError, match="no/such/dir"):
        small.save(tmp_path / "no" / "such" / "dir" / "m.json")
    y = small.generate(at=0.5)
    # no skeleton: AMC and BVH are clear errors, and nothing is written
    with pytest.raises(ValueError, match="needs an ASF skeleton"):
        small.write_amc(tmp_path / "x.amc", y)
    with pytest.raises(ValueError, match="a BVH file needs an ASF skeleton or a BVH hierarchy"):
        small.write_bvh(tmp_path / "x.bvh", y)
    with pytest.raises(ValueError, match="unknown output format '.txt'"):
        small.write(tmp_path / "x.txt", y)
    with pytest.raises(ValueError, match="poses to write \\(columns\\): expected 3, found 2"):
        small.write(tmp_path / "x.csv", y[:, :2])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]
    with pytest.raises(FileNotFoundError, match="missing.csv"):
        latent_dmp.read_csv(tmp_path / "missing.csv")
    (tmp_path / "t.csv").write_text("a,b\n1,2\n3,x\n")
    with pytest.raises(ValueError, match="t.csv:3"):
        latent_dmp.read_csv(tmp_path / "t.csv")
    with pytest.raises(ValueError, match="invalid segment '5-9'"):
        latent_dmp.read_amc("a.asf", "b.amc", ["5-9"])
    with pytest.raises(ValueError, match="empty"):
        latent_dmp.read_amc("a.asf", "b.amc", [(9, 5)])
    with pytest.raises(FileNotFoundError, match="a.asf"):
        latent_dmp.read_amc("a.asf", "b.amc", [(5, 9)])
    with pytest.raises(ValueError, match="unknown hand 'X'"):
        latent_dmp.read_amc("a.asf", "b.amc", [(5, 9)], hand="X")
