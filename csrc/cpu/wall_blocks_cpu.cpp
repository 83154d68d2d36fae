// CPU kernel of torchlight::wall_blocks: whether a solid plane blocks every segment from a box of ray
// starts to a light's square (torchlight/forward/walls.py explains the test and why it is exact).
//
// The wall test runs on the host, for a few hundred to a few hundred thousand (tile, light) rows per call,
// many calls per locate: in torch its twenty-odd small tensor ops cost more than the arithmetic.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

namespace torchlight {

at::Tensor wall_blocks_cpu(const at::Tensor& plane_in, const at::Tensor& lo_in, const at::Tensor& hi_in,
                           const at::Tensor& square_in, const at::Tensor& origin_in, const at::Tensor& axes_in,
                           const at::Tensor& deviation_in, const at::Tensor& holes_in, const at::Tensor& offset_in,
                           const at::Tensor& shape_in, double texel, double min_cosine) {
  const int64_t rows = plane_in.size(0);
  TORCH_CHECK(plane_in.dim() == 1 && plane_in.scalar_type() == at::kLong, "wall_blocks: plane must be int64 [M]");
  TORCH_CHECK(lo_in.sizes() == at::IntArrayRef({rows, 3}) && hi_in.sizes() == at::IntArrayRef({rows, 3}) &&
                  square_in.sizes() == at::IntArrayRef({rows, 4, 3}),
              "wall_blocks: lo, hi must be [M, 3] and square [M, 4, 3]");
  const int64_t planes = origin_in.size(0);
  TORCH_CHECK(origin_in.sizes() == at::IntArrayRef({planes, 3}) && axes_in.sizes() == at::IntArrayRef({planes, 3, 3}) &&
                  deviation_in.sizes() == at::IntArrayRef({planes}) &&
                  offset_in.sizes() == at::IntArrayRef({planes, 2}) && shape_in.sizes() == at::IntArrayRef({planes, 2}),
              "wall_blocks: origin [P, 3], axes [P, 3, 3], deviation [P], offset and shape [P, 2] expected");
  TORCH_CHECK(holes_in.dim() == 2 && holes_in.scalar_type() == at::kLong, "wall_blocks: holes must be int64 [H+1, W+1]");
  for (const at::Tensor* t : {&lo_in, &hi_in, &square_in, &origin_in, &axes_in, &deviation_in}) {
    TORCH_CHECK(t->scalar_type() == at::kDouble, "wall_blocks: coordinates must be float64");
  }
  TORCH_CHECK(offset_in.scalar_type() == at::kLong && shape_in.scalar_type() == at::kLong,
              "wall_blocks: offset and shape must be int64");
  for (const at::Tensor* t : {&plane_in, &lo_in, &hi_in, &square_in, &origin_in, &axes_in, &deviation_in, &holes_in,
                              &offset_in, &shape_in}) {
    TORCH_CHECK(t->device().is_cpu(), "wall_blocks: all inputs must be on the CPU");
  }
  TORCH_CHECK(texel > 0 && min_cosine > 0, "wall_blocks: texel and min_cosine must be positive");
  at::Tensor out = at::zeros({rows}, plane_in.options().dtype(at::kBool));
  if (rows == 0) return out;
  TORCH_CHECK(plane_in.min().item<int64_t>() >= 0 && plane_in.max().item<int64_t>() < planes,
              "wall_blocks: plane names a plane outside 0..", planes - 1);

  const at::Tensor plane_c = plane_in.contiguous(), lo_c = lo_in.contiguous(), hi_c = hi_in.contiguous(),
                   square_c = square_in.contiguous(), origin_c = origin_in.contiguous(), axes_c = axes_in.contiguous(),
                   deviation_c = deviation_in.contiguous(), holes_c = holes_in.contiguous(),
                   offset_c = offset_in.contiguous(), shape_c = shape_in.contiguous();
  const int64_t* plane = plane_c.data_ptr<int64_t>();
  const double *lo = lo_c.data_ptr<double>(), *hi = hi_c.data_ptr<double>(), *square = square_c.data_ptr<double>();
  const double *origin = origin_c.data_ptr<double>(), *axes = axes_c.data_ptr<double>();
  const double* deviation = deviation_c.data_ptr<double>();
  const int64_t* holes = holes_c.data_ptr<int64_t>();
  const int64_t *offset = offset_c.data_ptr<int64_t>(), *shape = shape_c.data_ptr<int64_t>();
  const int64_t holes_width = holes_c.size(1);
  bool* blocked = out.data_ptr<bool>();

  at::parallel_for(0, rows, 2048, [&](int64_t begin, int64_t end) {
    for (int64_t m = begin; m < end; ++m) {
      const int64_t p = plane[m];
      const double dev = deviation[p];
      if (!std::isfinite(dev)) continue;  // a mid-air plane blocks nothing
      const double* o = origin + 3 * p;
      const double* ax = axes + 9 * p;  // u, v, n
      // Along u, along v and height above the plane of the box's 8 corners and the square's 4.
      double box[3][8], far[3][4];
      for (int k = 0; k < 8; ++k) {
        const double c[3] = {(k & 1) ? hi[3 * m] : lo[3 * m], (k & 2) ? hi[3 * m + 1] : lo[3 * m + 1],
                             (k & 4) ? hi[3 * m + 2] : lo[3 * m + 2]};
        for (int a = 0; a < 3; ++a) {
          box[a][k] = (c[0] - o[0]) * ax[3 * a] + (c[1] - o[1]) * ax[3 * a + 1] + (c[2] - o[2]) * ax[3 * a + 2];
        }
      }
      for (int j = 0; j < 4; ++j) {
        const double* q = square + 12 * m + 3 * j;
        for (int a = 0; a < 3; ++a) {
          far[a][j] = (q[0] - o[0]) * ax[3 * a] + (q[1] - o[1]) * ax[3 * a + 1] + (q[2] - o[2]) * ax[3 * a + 2];
        }
      }
      // Both ends of every segment clear the plane (by twice the faces' deviation), on opposite sides.
      const double clear = 2 * dev + 2e-4;
      bool box_above = true, box_below = true, far_above = true, far_below = true;
      for (int k = 0; k < 8; ++k) {
        box_above &= box[2][k] > clear;
        box_below &= box[2][k] < -clear;
      }
      for (int j = 0; j < 4; ++j) {
        far_above &= far[2][j] > clear;
        far_below &= far[2][j] < -clear;
      }
      if (!((box_above && far_below) || (box_below && far_above))) continue;
      // Where each corner-to-corner segment meets the plane, their box, and how steeply they cross it.
      double steepest = INFINITY, longest = 0;
      double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
      for (int k = 0; k < 8; ++k) {
        for (int j = 0; j < 4; ++j) {
          const double dx = far[0][j] - box[0][k], dy = far[1][j] - box[1][k], ds = far[2][j] - box[2][k];
          steepest = std::min(steepest, std::fabs(ds));
          longest = std::max(longest, dx * dx + dy * dy + ds * ds);
          const double frac = box[2][k] / -ds;  // in (0, 1): the ends are apart
          const double px = box[0][k] + frac * dx, py = box[1][k] + frac * dy;
          x0 = std::min(x0, px);
          x1 = std::max(x1, px);
          y0 = std::min(y0, py);
          y1 = std::max(y1, py);
        }
      }
      const double cosine = steepest / std::max(std::sqrt(longest), 1e-12);
      if (!(cosine >= min_cosine)) continue;  // grazing: the faces' deviation moves the crossing too far
      if (!(std::isfinite(x0) && std::isfinite(x1) && std::isfinite(y0) && std::isfinite(y1))) continue;
      // Widened by what the faces' deviation from the plane can shift a crossing at that slant.
      const double tangent = std::sqrt(std::max(0.0, 1 - std::min(cosine, 1.0) * std::min(cosine, 1.0))) / cosine;
      const double margin = (clear * tangent + 1e-4) / texel;
      const int64_t c0 = static_cast<int64_t>(std::floor(x0 / texel - margin));
      const int64_t r0 = static_cast<int64_t>(std::floor(y0 / texel - margin));
      const int64_t c1 = static_cast<int64_t>(std::floor(x1 / texel + margin));
      const int64_t r1 = static_cast<int64_t>(std::floor(y1 / texel + margin));
      if (c0 < 0 || r0 < 0 || r1 >= shape[2 * p] || c1 >= shape[2 * p + 1]) continue;  // off the plane's texels
      // No texel that is not solid in rows r0..r1, columns c0..c1 (a summed-area table).
      const int64_t R0 = r0 + offset[2 * p], C0 = c0 + offset[2 * p + 1], R1 = r1 + offset[2 * p] + 1,
                    C1 = c1 + offset[2 * p + 1] + 1;
      const int64_t holes_inside = holes[R1 * holes_width + C1] - holes[R0 * holes_width + C1] -
                                   holes[R1 * holes_width + C0] + holes[R0 * holes_width + C0];
      blocked[m] = holes_inside == 0;
    }
  });
  return out;
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("wall_blocks", &wall_blocks_cpu); }

}  // namespace torchlight
