"""Fitting a σ² × template grid of punch models in parallel with Ray.

Models pickle (as their JSON model file), so Ray moves them between workers like any other
object; each fit releases the GIL and is deterministic for its seed, so the grid gives the
same models as a serial loop, on one machine or a cluster.

Needs Ray (not a dependency of latent-dmp):  pip install "ray>=2.60"
Run:                                          python examples/python/ray_grid.py
"""

from __future__ import annotations

from pathlib import Path

import ray

import latent_dmp

DATA = Path(__file__).resolve().parents[2] / "data" / "cmu"
TRAINING = [(2578, 2647), (348, 405), (3905, 3970)]
SIGMA2 = [1e-2, 1e-3, 1e-4, 1e-5]
TEMPLATES = ["line", "arc-shallow", "arc-deep", "s-curve"]


@ray.remote
def fit_cell(sigma2: float, template: str) -> tuple[float, str, latent_dmp.Model]:
    punches, _ = latent_dmp.read_amc(str(DATA / "13.asf"), str(DATA / "13_17.amc"), TRAINING, frames=33)
    return sigma2, template, latent_dmp.fit(punches, sigma2=sigma2, template=template, seed=0)


def main() -> None:
    ray.init()
    cells = ray.get([fit_cell.remote(s, t) for s in SIGMA2 for t in TEMPLATES])
    print("sigma2   template     e_m^JS mean (median)")
    for sigma2, template, model in cells:
        e = model.evaluate()["e_m_js"]
        print(f"{sigma2:<8g} {template:<12} {e['mean']:.3f} ({e['median']:.3f})")


if __name__ == "__main__":
    main()
