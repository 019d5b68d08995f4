"""Shared fixtures: the repository's data, the command-line tool, the three training punches."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

import latent_dmp

REPO = Path(__file__).resolve().parents[3]
DATA = REPO / "data"
ASF = str(DATA / "cmu" / "13.asf")
AMC = str(DATA / "cmu" / "13_17.amc")
#: The three training punches of the README (high, low, very low left jabs of CMU 13_17).
PUNCHES = [(2578, 2647), (348, 405), (3905, 3970)]
#: Another left jab of the trial, for evaluation.
NEW_JAB = (3449, 3525)


@pytest.fixture(scope="session")
def cli() -> Path:
    """The ``latent-dmp`` binary built by ``cargo build --release`` (or $LATENT_DMP_CLI)."""
    path = Path(os.environ.get("LATENT_DMP_CLI", REPO / "target" / "release" / "latent-dmp"))
    if not path.is_file():
        pytest.fail(f"{path}: build the command first (cargo build --release -p latent-dmp-cli)")
    return path


@pytest.fixture(scope="session")
def punches() -> latent_dmp.Demonstrations:
    demos, _ = latent_dmp.read_amc(ASF, AMC, PUNCHES, frames=33)
    return demos


@pytest.fixture(scope="session")
def model(punches: latent_dmp.Demonstrations) -> latent_dmp.Model:
    """The README's punch model (SS-GPLVM, 500 iterations, seed 0)."""
    return latent_dmp.fit(punches, seed=0)


def toy_demos(n: int = 3, t: int = 20, lengths: list[int] | None = None) -> list[NDArray[np.float64]]:
    """Small 3-D demonstrations differing in amplitude."""
    out = []
    for s in range(n):
        tt = lengths[s] if lengths else t
        u = np.linspace(0.0, 1.0, tt)[:, None]
        a = 1.0 + 0.3 * s
        out.append(np.hstack([np.sin(2.0 * a * u), a * np.cos(u), a * u**2]))
    return out
