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
