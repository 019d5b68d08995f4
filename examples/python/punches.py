"""The README's punch example in Python.

Fits the SS-GPLVM latent DMP model to the three training punches of CMU subject 13, trial 17
(high, low and very low left jabs), generates the punch half-way between the high and the
very low one, writes it as BVH (and AMC), and prints the model's errors on its own punches
and on the other four left jabs of the trial: the same numbers as

    latent-dmp fit --asf data/cmu/13.asf --amc data/cmu/13_17.amc \\
        --segment 2578:2647 --segment 348:405 --segment 3905:3970 --frames 33 --out punches.json
    latent-dmp generate --model punches.json --between 0 2 --at 0.5 --out mid.bvh
    latent-dmp evaluate --model punches.json --amc data/cmu/13_17.amc \\
        --segment 3449:3525 --segment 2020:2096 --segment 4423:4477 --segment 1172:1241

Run: python examples/python/punches.py [--out DIR]
(without --out it writes into a new temporary folder, never into the repository or the
current folder, and prints where).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import latent_dmp

DATA = Path(__file__).resolve().parents[2] / "data" / "cmu"
TRAINING = [(2578, 2647), (348, 405), (3905, 3970)]
OTHER_JABS = [(3449, 3525), (2020, 2096), (4423, 4477), (1172, 1241)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for mid.bvh and mid.amc (default: a new temporary folder)")
    args = parser.parse_args()
    if args.out is None:
        args.out = Path(tempfile.mkdtemp(prefix="latent-dmp-punches-"))
    args.out.mkdir(parents=True, exist_ok=True)
    asf, amc = str(DATA / "13.asf"), str(DATA / "13_17.amc")

    punches, names = latent_dmp.read_amc(asf, amc, TRAINING, frames=33)
    model = latent_dmp.fit(punches, seed=0)
    report = model.fit_report
    print(f"fitted {model.method} to {model.n_demos} punches of {len(names)} channels: "
          f"{report['iterations']} iterations, objective {report['objective']:.2f}")

    mid = model.generate(between=(0, 2), at=0.5)
    duration = model.resolve(between=(0, 2), at=0.5)["duration"]
    model.write_bvh(args.out / "mid.bvh", mid, frame_time=duration / (len(mid) - 1))
    model.write_amc(args.out / "mid.amc", mid)
    print(f"half-way punch: {mid.shape[0]} poses over {duration:.3f} s -> {args.out / 'mid.bvh'}")

    new, _ = latent_dmp.read_amc(asf, amc, OTHER_JABS)
    ev = model.evaluate(new)
    print("own punches (nMSE per channel, mean ± std, median):")
    for key, name in (("e_r", "e_r"), ("e_m_ls", "e_m^LS"), ("e_m_js", "e_m^JS")):
        s = ev[key]
        print(f"  {name:<7} {s['mean']:.4f} ± {s['std']:.4f}  (median {s['median']:.4f})")
    print("other jabs (nMSE; hand RMS cm):  endpoint  best-fit  task  copy  joint-DMP")
    for row in ev["new"]:
        print(f"  {row['segment']:<10} {row['e_m_js']:8.2f} {row['e_fit_js']:8.2f} {row['e_task_js']:6.2f} "
              f"{row['copy_nearest_js']:6.2f} {row['joint_dmp_js']:8.1f}   hand {row['point_rmse_cm']:.1f} cm")


if __name__ == "__main__":
    main()
