"""Overhead of the Python package against the Rust library on the pipeline benchmarks.

Times, on the three training punches of CMU 13_17 (3 × 33 poses, 59 channels), the same two
operations as `cargo bench -p latent-dmp --bench pipeline`:

* `fit_three_punches_ss_gplvm_500`: `latent_dmp.fit(demos, seed=0)` (the SS-GPLVM, 500 SCG
  iterations), median of `--fits` runs;
* `generate_api_one_punch`: `model.generate(between=(0, 2), at=0.5)` (33 poses), median over
  `--repeats` batches of `--loops` calls. The batches are short (about 0.5 ms), like divan's
  samples, so that on a busy machine the median is not inflated by the process being
  descheduled (long batches measure the machine's load, not the call).

Run it right before or after the divan benchmark (same machine state):

    python bench/python/overhead.py
    cargo bench -p latent-dmp --bench pipeline -- fit_three_punches generate_api_one_punch
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import latent_dmp

DATA = Path(__file__).resolve().parents[2] / "data" / "cmu"
TRAINING = [(2578, 2647), (348, 405), (3905, 3970)]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fits", type=int, default=5)
    p.add_argument("--loops", type=int, default=20)
    p.add_argument("--repeats", type=int, default=1000)
    args = p.parse_args()
    demos, _ = latent_dmp.read_amc(str(DATA / "13.asf"), str(DATA / "13_17.amc"), TRAINING, frames=33)

    fits = []
    for _ in range(args.fits):
        t = time.perf_counter()
        model = latent_dmp.fit(demos, seed=0)
        fits.append(time.perf_counter() - t)

    gen = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        for _ in range(args.loops):
            model.generate(between=(0, 2), at=0.5)
        gen.append((time.perf_counter() - t) / args.loops)

    print(f"fit_three_punches_ss_gplvm_500  median {statistics.median(fits) * 1e3:.1f} ms  "
          f"(min {min(fits) * 1e3:.1f} ms, {args.fits} fits)")
    print(f"generate_api_one_punch          median {statistics.median(gen) * 1e6:.2f} us  "
          f"(min {min(gen) * 1e6:.2f} us, {args.repeats} x {args.loops} calls)")


if __name__ == "__main__":
    main()
