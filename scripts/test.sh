#!/usr/bin/env bash
# Every test: the Rust workspace, then the Python package's pytest suite.
#
# The Python side runs in a virtual environment outside the source tree
# ($LATENT_DMP_VENV, default ${XDG_CACHE_HOME:-~/.cache}/latent-dmp-venv; made with
# ${PYTHON:-python3} ≥ 3.9 if missing). It installs maturin, numpy, pytest, mypy and Ray from
# the package index, builds the wheel into a temporary folder, installs it, runs pytest (which
# compares the package with the latent-dmp binary built here, and runs the Ray example on a
# local Ray instance against the same fits run serially) and mypy --strict on the tests and
# the example. Nothing is written into the source tree except Cargo's target/.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --release --workspace
# The binary the identity tests compare with (built by the tests above already).
cargo build --release -p latent-dmp-cli

venv="${LATENT_DMP_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/latent-dmp-venv}"
if [ ! -x "$venv/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install --quiet --upgrade pip
"$py" -m pip install --quiet "maturin>=1.16,<2" "numpy>=1.21" "pytest>=8" "mypy>=1.10"

# Ray is needed only by the scale-out test (test_ray_grid.py). If it cannot be installed here,
# that test is skipped and pytest's summary shows the reason (-rs); installed, it must run.
if "$py" -m pip install --quiet "ray>=2.60"; then
  export LATENT_DMP_REQUIRE_RAY=1
else
  echo "warning: Ray could not be installed: test_ray_grid.py will be skipped" >&2
fi

wheels="$(mktemp -d)"
trap 'rm -rf "$wheels"' EXIT
"$venv/bin/maturin" build --release --quiet -m crates/latent-dmp-py/Cargo.toml -o "$wheels"
"$py" -m pip install --quiet --force-reinstall --no-deps "$wheels"/latent_dmp-*.whl

export LATENT_DMP_CLI="$PWD/target/release/latent-dmp"
export PYTHONDONTWRITEBYTECODE=1
export MYPY_CACHE_DIR="$venv/mypy-cache"
"$py" -m pytest -q -rs -p no:cacheprovider crates/latent-dmp-py/tests
"$py" -m mypy --strict crates/latent-dmp-py/tests examples/python/punches.py
