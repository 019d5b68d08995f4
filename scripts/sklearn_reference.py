#!/usr/bin/env python3
"""Reference embeddings from scikit-learn for the `init` module tests.

Run once (from the repository root) with a Python that has numpy, scipy and scikit-learn:

    python scripts/sklearn_reference.py            # writes the reference files
    python scripts/sklearn_reference.py --timings  # only times the embeddings (BENCHMARKS-init.md)

It writes crates/latent-dmp/tests/data/sklearn/{swiss_roll.csv, reference.json}. The Rust
tests read only these files; nothing here is needed at test time.

Data sets
  anchor      crates/latent-dmp/tests/data/anchors/gplvm_anchor_data.csv (99 x 57)
  anchor40    its first 40 rows (N < D: the inner-product branch of PPCA)
  swiss_roll  make_swiss_roll(n_samples=200, noise=0.05, random_state=7) (200 x 3)

Embeddings (for q = 2 and 3)
  pca       PCA(q, whiten=True)                                   [whitened covariance PCA]
  isomap    Isomap(n_neighbors=8, q)                              [+ geodesic-distance summary]
  lle       LocallyLinearEmbedding(8, q, reg=1e-3, eigen_solver='dense')
  le        SpectralEmbedding(q, affinity='precomputed') on the heat-kernel affinity below

Heat-kernel affinity (van der Maaten's drtoolbox laplacian_eigen.m convention): symmetrised
6-NN distance graph (an edge if either point is among the other's 6 nearest neighbours),
squared edge lengths divided by their maximum, weights exp(-d^2 / (2 sigma^2)), sigma = 0.19.
"""
import json
import os
import sys
import time

import numpy as np
from sklearn.datasets import make_swiss_roll
from sklearn.decomposition import PCA
from sklearn.manifold import Isomap, LocallyLinearEmbedding, SpectralEmbedding
from sklearn.neighbors import kneighbors_graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TESTDATA = os.path.join(ROOT, "crates", "latent-dmp", "tests", "data")
OUT = os.path.join(TESTDATA, "sklearn")


def heat_affinity(y, k=6, sigma=0.19):
    g = kneighbors_graph(y, k, mode="distance").toarray()
    g = np.maximum(g, g.T)
    mask = g > 0
    d2 = g**2
    d2 = d2 / d2[mask].max()
    w = np.zeros_like(g)
    w[mask] = np.exp(-d2[mask] / (2.0 * sigma**2))
    return w


def timed(fn, reps=5):
    ts = []
    out = None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return out, float(np.median(ts))


def embeddings(y, name):
    res = {"n": int(y.shape[0]), "d": int(y.shape[1])}
    w = heat_affinity(y)
    iu = np.argwhere(np.triu(w) > 0)
    res["le_affinity"] = {
        "edges": int(len(iu)),
        "sum": float(w.sum()),
        "min": float(w[w > 0].min()),
        "triplets": [[int(i), int(j), float(w[i, j])] for i, j in iu],
    }
    timings = {}
    for q in (2, 3):
        e = {}
        e["pca"], timings[f"pca_q{q}"] = timed(lambda: PCA(n_components=q, whiten=True).fit_transform(y))
        if name != "anchor40":
            iso = Isomap(n_neighbors=8, n_components=q)
            e["isomap"], timings[f"isomap_q{q}"] = timed(lambda: iso.fit_transform(y))
            g = iso.dist_matrix_
            res.setdefault("geodesic", {
                "sum": float(g.sum()),
                "max": float(g.max()),
                "row0": g[0].tolist(),
                "row_last": g[-1].tolist(),
            })
            e["lle"], timings[f"lle_q{q}"] = timed(
                lambda: LocallyLinearEmbedding(
                    n_neighbors=8, n_components=q, reg=1e-3, eigen_solver="dense"
                ).fit_transform(y)
            )
            e["le"], timings[f"le_q{q}"] = timed(
                lambda: SpectralEmbedding(
                    n_components=q, affinity="precomputed", random_state=0
                ).fit_transform(heat_affinity(y))
            )
        res[f"q{q}"] = {k: np.asarray(v).tolist() for k, v in e.items()}
    res["timings_s"] = timings
    return res


def timings(y, reps=50):
    """Median wall time of each embedding on the anchor data, q = 2 (single-threaded BLAS)."""
    runs = [
        ("pca", lambda: PCA(n_components=2, whiten=True).fit_transform(y)),
        ("isomap", lambda: Isomap(n_neighbors=8, n_components=2).fit_transform(y)),
        ("lle", lambda: LocallyLinearEmbedding(n_neighbors=8, n_components=2, reg=1e-3,
                                               eigen_solver="dense").fit_transform(y)),
        ("le (affinity + SpectralEmbedding)", lambda: SpectralEmbedding(
            n_components=2, affinity="precomputed", random_state=0).fit_transform(heat_affinity(y))),
    ]
    for name, fn in runs:
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        print("%-36s fastest %8.3f ms  median %8.3f ms" % (name, min(ts) * 1e3, np.median(ts) * 1e3))


def main():
    import argparse

    ap = argparse.ArgumentParser(
        description="Reference embeddings from scikit-learn for the init tests (writes "
        "crates/latent-dmp/tests/data/sklearn/); --timings only times them.")
    ap.add_argument("--timings", action="store_true",
                    help="only time the embeddings on the anchor data (writes nothing)")
    args = ap.parse_args()
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        os.environ.setdefault("OMP_NUM_THREADS", "1")
    anchor = np.loadtxt(os.path.join(TESTDATA, "anchors", "gplvm_anchor_data.csv"), delimiter=",")
    if args.timings:
        timings(anchor)
        return
    swiss, _ = make_swiss_roll(n_samples=200, noise=0.05, random_state=7)
    os.makedirs(OUT, exist_ok=True)
    np.savetxt(os.path.join(OUT, "swiss_roll.csv"), swiss, delimiter=",", fmt="%.17g")
    import sklearn
    import scipy

    ref = {
        "generator": "scripts/sklearn_reference.py",
        "versions": {"sklearn": sklearn.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
                     "python": sys.version.split()[0]},
        "datasets": {
            "anchor": embeddings(anchor, "anchor"),
            "anchor40": embeddings(anchor[:40], "anchor40"),
            "swiss_roll": embeddings(swiss, "swiss_roll"),
        },
    }
    with open(os.path.join(OUT, "reference.json"), "w") as f:
        json.dump(ref, f, indent=None, separators=(",", ":"))
    for k, v in ref["datasets"].items():
        print(k, {t: "%.2f ms" % (s * 1e3) for t, s in v["timings_s"].items()})


if __name__ == "__main__":
    main()
