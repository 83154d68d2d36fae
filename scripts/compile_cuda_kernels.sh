#!/usr/bin/env bash
# Compiles the CUDA sources with plain nvcc for sm_80 and sm_90, so a broken kernel is caught on machines
# without a GPU or a CUDA torch:
#   - the kernels (csrc/cuda/*_kernel.cu, which include no torch header), warnings as errors;
#   - the torch glue (csrc/cuda/*_cuda.cu) against the installed torch's headers, compile only. A CPU
#     torch ships the CUDA headers but not the one CMake generates for CUDA builds
#     (c10/cuda/impl/cuda_cmake_macros.h), so a stand-in is supplied for this check.
#   bash scripts/compile_cuda_kernels.sh
set -euo pipefail
cd "$(dirname "$0")/.."
NVCC="${NVCC:-$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)}"
if [ ! -x "$NVCC" ]; then
  echo "compile_cuda_kernels: nvcc not found (set NVCC=/path/to/nvcc)" >&2
  exit 1
fi
PYTHON="${PYTHON:-python}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
ARCHS=(-gencode arch=compute_80,code=sm_80 -gencode arch=compute_90,code=sm_90)
for src in csrc/cuda/*_kernel.cu; do
  "$NVCC" -std=c++17 -O3 -I csrc -Werror all-warnings "${ARCHS[@]}" -c "$src" -o "$out/$(basename "$src" .cu).o"
  echo "nvcc ok: $src (sm_80, sm_90)"
done
if torch_include="$("$PYTHON" -c 'import os, torch; print(os.path.join(os.path.dirname(torch.__file__), "include"))' 2>/dev/null)"; then
  py_include="$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
  stub="$out/stub"
  if [ ! -f "$torch_include/c10/cuda/impl/cuda_cmake_macros.h" ]; then
    mkdir -p "$stub/c10/cuda/impl"
    printf '#pragma once\n#define C10_CUDA_BUILD_SHARED_LIBS\n' > "$stub/c10/cuda/impl/cuda_cmake_macros.h"
  fi
  # One translation unit for all the glue, so torch's headers are parsed once; the glue has no device
  # code of its own (the kernels above are checked for both architectures).
  glue="$out/all_glue.cu"
  for src in csrc/cuda/*_cuda.cu; do echo "#include \"$PWD/$src\"" >> "$glue"; done
  # -w: torch's own headers warn under C++17; the kernels above carry the warnings check.
  "$NVCC" -std=c++17 -O0 -w -I csrc -I "$stub" -I "$torch_include" -I "$torch_include/torch/csrc/api/include" \
    -I "$py_include" -gencode arch=compute_90,code=sm_90 -c "$glue" -o "$out/all_glue.o"
  echo "nvcc ok: $(ls csrc/cuda/*_cuda.cu | tr '\n' ' ')against torch's headers (compile only)"
else
  echo "compile_cuda_kernels: torch is not importable; the glue (csrc/cuda/*_cuda.cu) was not compiled" >&2
fi
