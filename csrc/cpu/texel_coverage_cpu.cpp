// CPU kernel of torchlight::texel_coverage.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "texel_coverage.h"

namespace torchlight {

// The checks of both kernels (the CUDA glue calls this too): shapes, types and devices, then the values a
// kernel would index with: offsets from 0 to T, never decreasing; finite corners; owners below P.
void check_texel_coverage_inputs(const at::Tensor& tri_xy, const at::Tensor& offsets, const at::Tensor& texel_plane,
                                 c10::DeviceType device) {
  TORCH_CHECK(tri_xy.dim() == 3 && tri_xy.size(1) == 3 && tri_xy.size(2) == 2,
              "texel_coverage: tri_xy must have shape [T, 3, 2], got ", tri_xy.sizes());
  TORCH_CHECK(tri_xy.scalar_type() == at::kFloat, "texel_coverage: tri_xy must be float32, got ",
              tri_xy.scalar_type());
  TORCH_CHECK(offsets.dim() == 1 && offsets.size(0) >= 1, "texel_coverage: plane_tri_offsets must have shape [P + 1]");
  TORCH_CHECK(offsets.scalar_type() == at::kLong, "texel_coverage: plane_tri_offsets must be int64");
  TORCH_CHECK(texel_plane.dim() == 2, "texel_coverage: texel_plane must have shape [H, W], got ", texel_plane.sizes());
  TORCH_CHECK(texel_plane.scalar_type() == at::kLong, "texel_coverage: texel_plane must be int64");
  for (const at::Tensor* t : {&tri_xy, &offsets, &texel_plane}) {
    TORCH_CHECK(t->device().type() == device, "texel_coverage: all inputs must be on ", device, ", got ",
                t->device());
  }
  const at::Tensor off = offsets.cpu();
  const int64_t num_planes = off.size(0) - 1;
  TORCH_CHECK(off[0].item<int64_t>() == 0 && off[num_planes].item<int64_t>() == tri_xy.size(0),
              "texel_coverage: plane_tri_offsets must start at 0 and end at T = ", tri_xy.size(0));
  TORCH_CHECK(num_planes == 0 || (off.slice(0, 1) >= off.slice(0, 0, num_planes)).all().item<bool>(),
              "texel_coverage: plane_tri_offsets must be non-decreasing");
  TORCH_CHECK(tri_xy.numel() == 0 || at::isfinite(tri_xy).all().item<bool>(),
              "texel_coverage: a triangle has a non-finite corner");
  TORCH_CHECK(texel_plane.numel() == 0 || texel_plane.max().item<int64_t>() < num_planes,
              "texel_coverage: texel_plane names a plane >= P = ", num_planes);
}

at::Tensor texel_coverage_cpu(const at::Tensor& tri_xy_in, const at::Tensor& offsets_in,
                              const at::Tensor& texel_plane_in) {
  check_texel_coverage_inputs(tri_xy_in, offsets_in, texel_plane_in, c10::DeviceType::CPU);
  const at::Tensor tri_xy = tri_xy_in.contiguous();
  const at::Tensor offsets = offsets_in.contiguous();
  const at::Tensor texel_plane = texel_plane_in.contiguous();
  const int64_t height = texel_plane.size(0), width = texel_plane.size(1);

  at::Tensor coverage = at::zeros({height, width}, tri_xy.options());
  const float* tri = tri_xy.data_ptr<float>();
  const int64_t* off = offsets.data_ptr<int64_t>();
  const int64_t* owner = texel_plane.data_ptr<int64_t>();
  float* out = coverage.data_ptr<float>();

  // Triangle by triangle over the texels its box covers (a texel at a time, as the CUDA threads do, costs
  // every texel all its plane's triangles: 4 s on the floor scene). Planes own disjoint texels, so threads
  // on different planes never write the same texel, and each texel adds its triangles in order, the
  // order of the CUDA kernel's texel_coverage_at: the same float sums.
  at::parallel_for(0, offsets.size(0) - 1, 1, [&](int64_t begin, int64_t end) {
    for (int64_t p = begin; p < end; ++p) {
      for (int64_t t = off[p]; t < off[p + 1]; ++t) {
        const float* c = tri + 6 * t;
        const float xmin = std::min({c[0], c[2], c[4]}), xmax = std::max({c[0], c[2], c[4]});
        const float ymin = std::min({c[1], c[3], c[5]}), ymax = std::max({c[1], c[3], c[5]});
        const int64_t c0 = std::max<int64_t>(0, static_cast<int64_t>(std::floor(xmin)));
        const int64_t c1 = std::min<int64_t>(width - 1, static_cast<int64_t>(std::ceil(xmax)) - 1);
        const int64_t r0 = std::max<int64_t>(0, static_cast<int64_t>(std::floor(ymin)));
        const int64_t r1 = std::min<int64_t>(height - 1, static_cast<int64_t>(std::ceil(ymax)) - 1);
        for (int64_t row = r0; row <= r1; ++row) {
          for (int64_t col = c0; col <= c1; ++col) {
            if (owner[row * width + col] != p) continue;
            out[row * width + col] += triangle_texel_area(c, static_cast<float>(col), static_cast<float>(row));
          }
        }
      }
    }
  });
  coverage.clamp_max_(1.f);
  return coverage;
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("texel_coverage", &texel_coverage_cpu); }

}  // namespace torchlight
