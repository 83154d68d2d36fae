#!/usr/bin/env bash
# One script for a GPU machine: builds the CUDA extension, runs the CUDA tests, times the kernels (and
# `locate`, where the scene stack is installed), and writes a short table.
#   bash scripts/gpu_check.sh [OUT_DIR]        (default: $OUT, else bench_results/gpu)
# It needs a CUDA build of torch and nvcc. The kernel timings read the first-pass inputs written on any
# machine with the full stack (open3d cannot be carried to a machine without network):
#   python scripts/bench_contour.py --scene teaser --dump bench_results/contour_inputs_teaser.pt
#   python scripts/bench_contour.py --scene floor --dump bench_results/contour_inputs_floor.pt
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-${OUT:-bench_results/gpu}}"
mkdir -p "$out"
PY="${PYTHON:-python}"
export PYTHONUNBUFFERED=1
summary="$out/summary.txt"
: > "$summary"
note() { echo "$*" | tee -a "$summary"; }

note "== machine: $(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null || echo 'no nvidia-smi')"
note "== $($PY -c 'import torch; print("torch", torch.__version__, "CUDA", torch.version.cuda, "GPU visible:", torch.cuda.is_available())')"

# 1. Build the extension with its CUDA kernels (no dependency resolution: the machine may be offline).
#    GPU_CHECK_SKIP_BUILD=1 keeps the installed build (to try the rest of the script anywhere).
export TORCH_CUDA_ARCH_LIST="${TORCH_CUDA_ARCH_LIST:-9.0}" MAX_JOBS="${MAX_JOBS:-16}"
if [ "${GPU_CHECK_SKIP_BUILD:-0}" != 1 ]; then
  start=$(date +%s)
  if ! FORCE_CUDA=1 $PY -m pip install --no-build-isolation --no-deps -e . > "$out/build.log" 2>&1; then
    tail -40 "$out/build.log"
    note "== build FAILED (log: $out/build.log)"
    exit 1
  fi
  note "== build: $(( $(date +%s) - start )) s for TORCH_CUDA_ARCH_LIST=$TORCH_CUDA_ARCH_LIST"
fi
gpu=$($PY -c 'import torch; print(int(torch.cuda.is_available()))')
note "== $($PY -c 'import torch, torchlight.ops as o; d = torch.device("cuda"); print("CUDA kernels:", ", ".join(f"{op} {o.has_kernel(op, d)}" for op in ("contour_candidates", "deformed_ellipses", "texel_coverage")))')"

# 2. The CUDA tests (the op files run whole: their CPU tests are quick), and the GPU round trip where
#    open3d, kornia and trimesh are installed.
tests=(tests/test_ops.py tests/test_contour.py tests/test_ellipse.py)
stack=0
if $PY -c "import open3d, kornia, trimesh" 2>/dev/null; then
  stack=1
  tests+=(tests/test_locate.py::test_round_trip_on_the_gpu_finds_the_cpu_lights
          tests/test_luminaire_votes.py::test_cuda_kernel_matches_the_cpu_kernel)
fi
$PY -m pytest -q -rs "${tests[@]}" 2>&1 | tee "$out/tests.log" | tail -15
note "== tests: $(tail -1 "$out/tests.log")"
[ "$stack" = 1 ] || note "== open3d/kornia/trimesh missing: locate and the GPU round trip were not run"

# 3. Kernel timings at the paper's scale, CPU against GPU, with the agreement check.
for scene in teaser floor; do
  inputs="bench_results/contour_inputs_$scene.pt"
  if [ -f "$inputs" ]; then
    $PY scripts/bench_contour.py --inputs "$inputs" --repeat 3 --json "$out/contour_$scene.json" 2>&1 | tee -a "$summary"
  elif [ "$stack" = 1 ]; then
    $PY scripts/bench_contour.py --scene "$scene" --repeat 3 --json "$out/contour_$scene.json" 2>&1 | tee -a "$summary"
  else
    note "== $inputs missing: no kernel timing for $scene"
  fi
done

# 4. locate end to end on the GPU, per stage (needs the scene stack).
if [ "$stack" = 1 ] && [ "$gpu" = 1 ]; then
  for scene in teaser floor; do
    $PY scripts/bench_locate.py --scene "$scene" --device cuda --repeat 1 --json "$out/locate_${scene}_cuda.json" 2>&1 \
      | tee -a "$summary"
  done
fi
note "== done: $out"
