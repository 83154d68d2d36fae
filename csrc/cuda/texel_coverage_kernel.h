// Launcher of the texel-coverage CUDA kernel; plain C++ so torch glue and nvcc-only builds share it.
#pragma once

#include <cuda_runtime.h>

#include "texel_coverage.h"

namespace torchlight {

// Fills params.coverage on `stream`; returns the launch error (cudaSuccess when the launch worked).
cudaError_t launch_texel_coverage(const TexelCoverageParams& params, cudaStream_t stream);

}  // namespace torchlight
