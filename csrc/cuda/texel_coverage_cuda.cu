// Torch glue of the texel-coverage CUDA kernel: checks inputs, fills the params, launches.
#include <c10/cuda/CUDAStream.h>
#include <c10/cuda/CUDAException.h>
#include <c10/cuda/CUDAGuard.h>
#include <torch/library.h>
#include <ATen/ATen.h>

#include "cuda/texel_coverage_kernel.h"

namespace torchlight {

void check_texel_coverage_inputs(const at::Tensor& tri_xy, const at::Tensor& offsets, const at::Tensor& texel_plane,
                                 c10::DeviceType device);

at::Tensor texel_coverage_cuda(const at::Tensor& tri_xy_in, const at::Tensor& offsets_in,
                               const at::Tensor& texel_plane_in) {
  check_texel_coverage_inputs(tri_xy_in, offsets_in, texel_plane_in, c10::DeviceType::CUDA);
  const c10::cuda::CUDAGuard guard(tri_xy_in.device());
  const at::Tensor tri_xy = tri_xy_in.contiguous();
  const at::Tensor offsets = offsets_in.contiguous();
  const at::Tensor texel_plane = texel_plane_in.contiguous();
  at::Tensor coverage = at::empty(texel_plane.sizes(), tri_xy.options());

  TexelCoverageParams params;
  params.tri_xy = tri_xy.data_ptr<float>();
  params.plane_tri_offsets = offsets.data_ptr<int64_t>();
  params.texel_plane = texel_plane.data_ptr<int64_t>();
  params.coverage = coverage.data_ptr<float>();
  params.num_planes = offsets.size(0) - 1;
  params.height = texel_plane.size(0);
  params.width = texel_plane.size(1);
  C10_CUDA_CHECK(launch_texel_coverage(params, c10::cuda::getCurrentCUDAStream()));
  C10_CUDA_KERNEL_LAUNCH_CHECK();
  return coverage;
}

TORCH_LIBRARY_IMPL(torchlight, CUDA, m) { m.impl("texel_coverage", &texel_coverage_cuda); }

}  // namespace torchlight
