"""Fitting a σ² × template grid of punch models in parallel with Ray.

Models pickle (as their JSON model file), so Ray moves them between workers like any other
object; each fit releases the GIL and is deterministic for its seed, so the grid gives the
same models as a serial loop, on one machine or a cluster (the test suite checks this
number for number: crates/latent-dmp-py/tests/test_ray_grid.py).

Needs Ray (not a dependency of latent-dmp):  pip install "ray>=2.60"
Run on this machine:                          python examples/python/ray_grid.py
Run on a cluster (Ray's head node address):   python examples/python/ray_grid.py --address ray://head:10001
"""

from __future__ import annotations

import argparse
from pathlib import Path

import ray

import latent_dmp

DATA = Path(__file__).resolve().parents[2] / "data" / "cmu"
TRAINING = [(2578, 2647), (348, 405), (3905, 3970)]
SIGMA2 = [1e-2, 1e-3, 1e-4, 1e-5]
TEMPLATES = ["line", "arc-shallow", "arc-deep", "s-curve"]
CELLS = [(s, t) for s in SIGMA2 for t in TEMPLATES]


def fit_cell(sigma2: float, template: str, iterations: int = 500) -> latent_dmp.Model:
    """One cell of the grid: the three training punches fitted with this σ² and template."""
    punches, _ = latent_dmp.read_amc(str(DATA / "13.asf"), str(DATA / "13_17.amc"), TRAINING, frames=33)
    return latent_dmp.fit(punches, sigma2=sigma2, template=template, iterations=iterations, seed=0)


fit_cell_remote = ray.remote(fit_cell)


def fit_grid(cells: list[tuple[float, str]], iterations: int = 500) -> list[latent_dmp.Model]:
    """Every cell fitted as a Ray task (on whatever `ray.init` connected to), in order."""
    return ray.get([fit_cell_remote.remote(s, t, iterations) for s, t in cells])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--address", help="a Ray cluster (default: a local Ray instance)")
    args = parser.parse_args()
    ray.init(address=args.address)
    models = fit_grid(CELLS)
    print("sigma2   template     e_m^JS mean (median)")
    for (sigma2, template), model in zip(CELLS, models):
        e = model.evaluate()["e_m_js"]
        print(f"{sigma2:<8g} {template:<12} {e['mean']:.3f} ({e['median']:.3f})")


if __name__ == "__main__":
    main()
