"""Models pickle (as their model file) and cross process boundaries: a σ² × template grid of
fits through ProcessPoolExecutor equals the same fits in this process."""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from numpy.typing import NDArray

import latent_dmp


def test_pickle_round_trip(model: latent_dmp.Model) -> None:
    back = pickle.loads(pickle.dumps(model))
    assert isinstance(back, latent_dmp.Model)
    assert back.to_json() == model.to_json()
    assert np.array_equal(back.generate(at=0.3), model.generate(at=0.3))
    assert copy.deepcopy(model).to_json() == model.to_json()
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        assert pickle.loads(pickle.dumps(model, protocol=protocol)).fit_report == model.fit_report


def fit_cell(demos: list[NDArray[np.float64]], sigma2: float, template: str) -> latent_dmp.Model:
    """One cell of the grid (runs in a worker process)."""
    return latent_dmp.fit(demos, sigma2=sigma2, template=template, iterations=60, seed=3)


def test_process_pool_grid(punches: latent_dmp.Demonstrations) -> None:
    demos = list(punches)
    grid = [(s, t) for s in (1e-3, 1e-5) for t in ("line", "arc-deep")]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx) as pool:
        futures = [pool.submit(fit_cell, demos, s, t) for s, t in grid]
        models = [f.result() for f in futures]
    for (s, t), m in zip(grid, models):
        assert m.to_json() == fit_cell(demos, s, t).to_json()
    # the grid's cells differ, and every model generates in this process
    assert len({m.to_json() for m in models}) == len(grid)
    assert all(m.generate(at=0.5).shape == (33, 59) for m in models)
