// CUDA kernels of the deformed ellipse and its vote table. Includes no torch header: CI compiles it
// with plain nvcc. The math is csrc/deformed_ellipse.h, the same code the CPU kernels run.
#include "cuda/ellipse_kernel.h"
#include "deformed_ellipse.h"

namespace torchlight {

// One thread per table node.
__global__ void build_ellipse_table_kernel(double* table) {
  const int index = blockIdx.x * blockDim.x + threadIdx.x;
  if (index >= kTableAlphas * kTableWs) return;
  build_table_entry(index / kTableWs, index % kTableWs, table);
}

// One thread per entry.
__global__ void deformed_ellipses_kernel(const double* alpha, const double* ratio, const double* table, int64_t n,
                                         double* out) {
  const int64_t i = static_cast<int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const DeformedEllipse e = table != nullptr && table_covers(alpha[i], ratio[i]) ? lookup_ellipse(table, alpha[i], ratio[i])
                                                                                 : fit_contour_ellipse(alpha[i], ratio[i]);
  out[4 * i] = e.a;
  out[4 * i + 1] = e.b;
  out[4 * i + 2] = e.d;
  out[4 * i + 3] = e.y_m;
}

cudaError_t launch_build_ellipse_table(double* table, cudaStream_t stream) {
  const int threads = 128, count = kTableAlphas * kTableWs;
  build_ellipse_table_kernel<<<(count + threads - 1) / threads, threads, 0, stream>>>(table);
  return cudaGetLastError();
}

cudaError_t launch_deformed_ellipses(const double* alpha, const double* ratio, const double* table, int64_t n,
                                     double* out, cudaStream_t stream) {
  if (n == 0) return cudaSuccess;
  const int threads = 128;
  const int blocks = static_cast<int>((n + threads - 1) / threads);
  deformed_ellipses_kernel<<<blocks, threads, 0, stream>>>(alpha, ratio, table, n, out);
  return cudaGetLastError();
}

}  // namespace torchlight
