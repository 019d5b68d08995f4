"""The Python package and the ``latent-dmp`` command give the same numbers on the three
punches: fit (the model file, bitwise), generate (every output format, byte for byte),
evaluate (the ``--json`` rows), and each side uses the other's model files."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import latent_dmp
from conftest import AMC, ASF, NEW_JAB, PUNCHES


def run(cli: Path, *args: str) -> str:
    res = subprocess.run([str(cli), *args], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return res.stdout


def without_inputs(model_json: str) -> dict[str, Any]:
    """The model file without its provenance inputs (the command line or the Python call)."""
    d: dict[str, Any] = json.loads(model_json)
    d["provenance"]["inputs"] = []
    return d


@pytest.fixture(scope="module")
def cli_model(cli: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "punches.json"
    segs = [a for s, e in PUNCHES for a in ("--segment", f"{s}:{e}")]
    run(cli, "fit", "--asf", ASF, "--amc", AMC, *segs, "--frames", "33", "--out", str(out))
    return out


def test_fit_equals_the_cli_model(cli_model: Path, model: latent_dmp.Model) -> None:
    cli_json = cli_model.read_text()
    assert without_inputs(model.to_json()) == without_inputs(cli_json)
    # and the JSON text itself, once the inputs are aligned
    loaded = json.loads(cli_json)
    assert json.loads(model.to_json())["latent"] == loaded["latent"]


@pytest.mark.parametrize("ext", ["npy", "csv", "bvh", "amc"])
def test_generate_equals_the_cli(cli: Path, cli_model: Path, model: latent_dmp.Model, tmp_path: Path, ext: str) -> None:
    cli_out = tmp_path / f"cli.{ext}"
    run(cli, "generate", "--model", str(cli_model), "--between", "0", "2", "--at", "0.5", "--out", str(cli_out))
    mid = model.generate(between=(0, 2), at=0.5)
    py_out = tmp_path / f"py.{ext}"
    r = model.resolve(between=(0, 2), at=0.5)
    model.write(py_out, mid, frame_time=r["duration"] / (len(mid) - 1))
    assert py_out.read_bytes() == cli_out.read_bytes()
    if ext == "npy":
        assert np.array_equal(np.load(cli_out), mid)


def test_generate_options_equal_the_cli(cli: Path, cli_model: Path, model: latent_dmp.Model, tmp_path: Path) -> None:
    cases: list[tuple[list[str], dict[str, Any]]] = [
        (["--at", "0.25", "--frames", "50", "--tau", "2"], {"at": 0.25, "n": 50, "tau": 2.0}),
        (["--z0", "-1.2,0.1", "--goal", "1.5,-0.2"], {"z0": [-1.2, 0.1], "goal": [1.5, -0.2]}),
        (["--hand-height", "0.05"], {"task": 0.05}),
        (["--at", "1.3", "--extrapolate"], {"at": 1.3, "extrapolate": True}),
    ]
    for k, (args, kwargs) in enumerate(cases):
        out = tmp_path / f"c{k}.npy"
        run(cli, "generate", "--model", str(cli_model), *args, "--out", str(out))
        assert np.array_equal(np.load(out), model.generate(**kwargs)), args


def test_models_cross_over(cli: Path, cli_model: Path, model: latent_dmp.Model, tmp_path: Path) -> None:
    # a CLI model used from Python
    from_cli = latent_dmp.load(cli_model)
    assert np.array_equal(from_cli.generate(at=0.5), model.generate(at=0.5))
    # a Python model used by the CLI
    p = tmp_path / "py.json"
    model.save(p)
    out = tmp_path / "from_py.npy"
    run(cli, "generate", "--model", str(p), "--at", "0.7", "--out", str(out))
    assert np.array_equal(np.load(out), model.generate(at=0.7))


def test_evaluate_equals_the_cli(cli: Path, cli_model: Path, model: latent_dmp.Model) -> None:
    s, e = NEW_JAB
    text = run(cli, "evaluate", "--model", str(cli_model), "--amc", AMC, "--segment", f"{s}:{e}", "--fit-iters", "10", "--json")
    new, _ = latent_dmp.read_amc(ASF, AMC, [NEW_JAB])
    assert model.evaluate(new, fit_iterations=10) == json.loads(text)
    own = run(cli, "evaluate", "--model", str(cli_model), "--json")
    assert model.evaluate() == json.loads(own)


# Every combination of a request's optional parts, given to the command line and to the
# Python package: the same poses and measured task value, or the same refusal.
PARTS = ["at", "between", "z0", "goal", "start_pose", "goal_pose", "task", "hand_height", "duration"]


@pytest.fixture(scope="module")
def small_model(punches: latent_dmp.Demonstrations, tmp_path_factory: pytest.TempPathFactory) -> tuple[latent_dmp.Model, Path]:
    """A PCA model of the three punches (fast to fit and to project)."""
    m = latent_dmp.fit(punches, method="pca")
    path = tmp_path_factory.mktemp("parts") / "pca.json"
    m.save(path)
    return m, path


def test_every_combination_of_request_parts_agrees_with_the_cli(
    cli: Path, small_model: tuple[latent_dmp.Model, Path], punches: latent_dmp.Demonstrations, tmp_path: Path
) -> None:
    import itertools
    from concurrent.futures import ThreadPoolExecutor

    model, path = small_model
    heights = sorted(h for h in model.task_values if isinstance(h, float))
    start, end = punches[1][0], punches[2][-1]
    np.save(tmp_path / "start.npy", start[None, :])
    np.save(tmp_path / "end.npy", end[None, :])
    z0 = model.resolve(at=0.3)["z0"]
    goal = model.resolve(at=0.6)["goal"]
    values: dict[str, tuple[list[str], Any]] = {
        "at": (["--at", "0.25"], 0.25),
        "between": (["--between", "0", "1"], (0, 1)),
        "z0": (["--z0", ",".join(repr(float(v)) for v in z0)], z0),
        "goal": (["--goal", ",".join(repr(float(v)) for v in goal)], goal),
        "start_pose": (["--start-pose", str(tmp_path / "start.npy")], start),
        "goal_pose": (["--goal-pose", str(tmp_path / "end.npy")], end),
        "task": (["--task", repr(0.5 * (heights[0] + heights[1]))], 0.5 * (heights[0] + heights[1])),
        "hand_height": (["--hand-height", repr(0.5 * (heights[1] + heights[2]))], 0.5 * (heights[1] + heights[2])),
        "duration": (["--duration", "0.4"], 0.4),
    }
    combos = [c for r in range(len(PARTS) + 1) for c in itertools.combinations(PARTS, r)]

    def cli_run(k: int) -> subprocess.CompletedProcess[str]:
        args = [a for p in combos[k] for a in values[p][0]]
        out = tmp_path / f"c{k}.npy"
        return subprocess.run(
            [str(cli), "generate", "--model", str(path), *args, "--json", "--out", str(out)],
            capture_output=True,
            text=True,
        )

    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(cli_run, range(len(combos))))
    outcomes: dict[str, int] = {}
    for k, (combo, res) in enumerate(zip(combos, results)):
        kwargs = {p: values[p][1] for p in combo}
        try:
            poses, info = model.generate(**kwargs, return_info=True)
        except ValueError as e:
            assert res.returncode != 0, (combo, "the CLI accepted what Python refused", str(e))
            line = res.stderr.strip().splitlines()[-1]
            assert line.startswith("error: "), res.stderr
            assert line[len("error: "):] == str(e) or line.endswith(": " + str(e)), (combo, line, str(e))
            outcomes[str(e)] = outcomes.get(str(e), 0) + 1
            continue
        assert res.returncode == 0, (combo, res.stderr)
        assert np.array_equal(np.load(tmp_path / f"c{k}.npy"), poses), combo
        assert isinstance(info, dict)
        (movement,) = json.loads(res.stdout)["movements"]
        assert movement["task_value"] == info["task_value"], combo
        assert movement["duration"] == info["duration"], combo
        outcomes["ok"] = outcomes.get("ok", 0) + 1
    assert len(combos) == 2 ** len(PARTS)
    # every form is served somewhere, and several distinct refusals are exercised
    assert outcomes["ok"] >= 6 and len(outcomes) >= 6, outcomes
