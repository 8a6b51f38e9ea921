#!/usr/bin/env bash
# The bench on a CUDA machine: MP-PIC cold flow at 1e5, 1e6 and 4e6 parcels on the closed
# bubbling box (Taichi's CUDA backend, device memory sized from the largest case), then the
# FCC regenerator's whole-vessel step cost at its documented fine resolution (10 cm cells,
# 1.5e6 parcels, past the start's dt ramp at the 5 ms cap: the README's CPU figures were
# timed the same way), cold flow and with its species, heat and coke burn. Prints the tables
# (wall/sim_s: wall seconds per simulated second; the H100 target is 1.8) and the
# ns_per_parcel_step lines.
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
python3 -m reactor_designer bench --arch gpu --plant fcc_regenerator_industrial \
  --set numerics.cell_size="10 cm" --set numerics.dt_max="5 ms" --parcels 1500000 \
  --steps 3 --warmup 40 --repeats 3 --no-floor --compare-effects "$@"
