#!/usr/bin/env bash
# The bench on a CUDA machine: MP-PIC cold flow at 1e5, 1e6 and 4e6 parcels on the closed
# bubbling box (Taichi's CUDA backend, device memory sized from the largest case), then the
# FCC regenerator's whole-vessel step cost. Prints the tables and the ns_per_parcel_step lines.
#
#   bash benchmarks/gpu.sh [--steps N] [--repeats N]     (from the repository root)
#
# Needs an NVIDIA GPU with its driver; Taichi compiles the kernels for it on the first run
# (a few minutes) and caches them in $REACTOR_DESIGNER_CACHE.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -c "import taichi as ti; ti.init(arch=ti.cuda); assert ti.lang.impl.current_cfg().arch == ti.cuda, 'no CUDA device'" \
  || { echo "gpu.sh: no CUDA device found by Taichi" >&2; exit 2; }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true
python3 benchmarks/bench_mppic.py --arch gpu --sizes 1e5 1e6 4e6 "$@"
python3 -m reactor_designer bench --arch gpu --plant fcc_regenerator_industrial --parcels 1000000 --no-floor "$@"
