// Launchers of the deformed-ellipse CUDA kernels; plain C++ so torch glue and nvcc-only builds share it.
#pragma once

#include <cuda_runtime.h>
#include <stdint.h>

namespace torchlight {

// Fills table[kTableAlphas * kTableWs * 4] (device memory, csrc/deformed_ellipse.h) on `stream`.
cudaError_t launch_build_ellipse_table(double* table, cudaStream_t stream);

// out[n, 4] = (a, b, d, y_m) for every (alpha, ratio); from `table` where it covers the entry (when
// table is not null), else by the per-vote fit. All pointers are device memory.
cudaError_t launch_deformed_ellipses(const double* alpha, const double* ratio, const double* table, int64_t n,
                                     double* out, cudaStream_t stream);

}  // namespace torchlight
