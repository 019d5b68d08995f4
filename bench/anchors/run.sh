#!/usr/bin/env bash
# Side-by-side benchmark of latent-dmp against GPy, scikit-learn, movement-primitives and
# pydmps, with agreement checks (see compare.py for the workloads and thresholds).
#
#   bench/anchors/run.sh [--quick] [--only coupling]
#
# Environment:
#   ANCHORS_VENV  Python environment to create / reuse (default /tmp/latent-dmp-anchors;
#                 must be outside the repository)
#   ANCHORS_OUT   JSON record of the run (default $ANCHORS_VENV/last-run.json)
#   PYTHON        interpreter used to create the environment (default python3)
#   CARGO_TARGET_DIR  honoured as by cargo (default target/ in the repository)
#
# The Python side runs with BLAS and OpenMP single-threaded. Exit status 1 if an agreement
# check fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
VENV="${ANCHORS_VENV:-/tmp/latent-dmp-anchors}"
OUT="${ANCHORS_OUT:-$VENV/last-run.json}"
PYTHON="${PYTHON:-python3}"

case "$(realpath -m "$VENV")/" in
  "$ROOT"/*) echo "ANCHORS_VENV must be outside the repository ($ROOT)" >&2; exit 2 ;;
esac

# Pinned versions the record in BENCHMARKS.md was measured with. pytransform3d is imported
# by movement-primitives but not declared as its dependency.
PACKAGES=(
  "numpy==2.4.6" "scipy==1.17.1" "scikit-learn==1.9.1" "threadpoolctl==3.8.0"
  "GPy==1.15.0" "paramz==0.10.0"
  "movement-primitives==0.9.1" "pytransform3d==3.18.0" "pydmps==0.2"
)

if [ ! -x "$VENV/bin/python" ]; then
  echo "== creating $VENV"
  "$PYTHON" -m venv "$VENV"
fi
STAMP="$VENV/.latent-dmp-anchors-packages"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "${PACKAGES[*]}" ]; then
  echo "== installing ${PACKAGES[*]}"
  "$VENV/bin/pip" install --quiet --disable-pip-version-check "${PACKAGES[@]}"
  echo "${PACKAGES[*]}" > "$STAMP"
fi

echo "== building the latent-dmp workloads (release)"
(cd "$ROOT" && cargo build --release --quiet -p latent-dmp --example anchor_workloads)
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET" in /*) ;; *) TARGET="$ROOT/$TARGET" ;; esac
BIN="$TARGET/release/examples/anchor_workloads"

echo "== running (this takes a few minutes)"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
exec "$VENV/bin/python" "$ROOT/bench/anchors/compare.py" --rust "$BIN" --out "$OUT" "$@"
