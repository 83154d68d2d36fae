#!/usr/bin/env bash
# Compiles the CUDA kernels (the csrc/cuda/*_kernel.cu files, which include no torch header) with plain
# nvcc for sm_80 and sm_90, so a broken kernel is caught on machines without a GPU or a CUDA torch.
#   bash scripts/compile_cuda_kernels.sh
set -euo pipefail
cd "$(dirname "$0")/.."
NVCC="${NVCC:-$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)}"
if [ ! -x "$NVCC" ]; then
  echo "compile_cuda_kernels: nvcc not found (set NVCC=/path/to/nvcc)" >&2
  exit 1
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for src in csrc/cuda/*_kernel.cu; do
  "$NVCC" -std=c++17 -O3 -I csrc -Werror all-warnings \
    -gencode arch=compute_80,code=sm_80 -gencode arch=compute_90,code=sm_90 \
    -c "$src" -o "$out/$(basename "$src" .cu).o"
  echo "nvcc ok: $src (sm_80, sm_90)"
done
