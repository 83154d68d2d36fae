// CUDA kernel of torchlight::texel_coverage. Includes no torch header: CI compiles it with plain nvcc.
#include "cuda/texel_coverage_kernel.h"

namespace torchlight {

// One thread per atlas texel: it sums its plane's triangles in order, exactly as the CPU kernel does
// for that texel, so no atomics are needed and the result is deterministic.
__global__ void texel_coverage_kernel(TexelCoverageParams p) {
  const int64_t index = static_cast<int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (index >= p.height * p.width) return;
  const int64_t plane = p.texel_plane[index];
  if (plane < 0 || plane >= p.num_planes) {
    p.coverage[index] = 0.f;
    return;
  }
  const int64_t row = index / p.width, col = index % p.width;
  p.coverage[index] =
      texel_coverage_at(p.tri_xy, p.plane_tri_offsets[plane], p.plane_tri_offsets[plane + 1], row, col);
}

cudaError_t launch_texel_coverage(const TexelCoverageParams& params, cudaStream_t stream) {
  const int64_t count = params.height * params.width;
  if (count == 0) return cudaSuccess;
  const int threads = 256;
  const int blocks = static_cast<int>((count + threads - 1) / threads);
  texel_coverage_kernel<<<blocks, threads, 0, stream>>>(params);
  return cudaGetLastError();
}

}  // namespace torchlight
