// CPU kernel of torchlight::best_transfer: for every receiver, the most irradiance per unit power a
// Lambertian light gives it from any of a set of places (eq. 2, no shadows): the reach of a standard
// light (torchlight/inverse/standard_power.py, power_needed).
//
// All places at every receiver is [S, C] work (a building's vote points against its mount: 47k x 4096).
// Eq. 2 is at most 1 / (pi r^2) at distance r (both cosines are at most r), so once a receiver has a
// value b from a sparse first look, places farther than 1 / sqrt(pi b) cannot beat it: only the cubes
// of a grid over the places that come nearer are searched. Double precision throughout.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace torchlight {

at::Tensor best_transfer_cpu(const at::Tensor& points_in, const at::Tensor& normals_in, const at::Tensor& places_in,
                             const at::Tensor& place_normals_in) {
  for (const at::Tensor* t : {&points_in, &normals_in, &places_in, &place_normals_in}) {
    TORCH_CHECK(t->scalar_type() == at::kDouble && t->device().is_cpu() && t->dim() == 2 && t->size(1) == 3,
                "best_transfer: points, normals, places and place normals must be float64 [*, 3] on the CPU");
  }
  const int64_t S = points_in.size(0), C = places_in.size(0);
  TORCH_CHECK(normals_in.size(0) == S && place_normals_in.size(0) == C, "best_transfer: one normal per point and place");
  const at::Tensor points_c = points_in.contiguous(), normals_c = normals_in.contiguous(), places_c = places_in.contiguous(),
                   place_normals_c = place_normals_in.contiguous();
  const double *points = points_c.data_ptr<double>(), *normals = normals_c.data_ptr<double>(),
               *places = places_c.data_ptr<double>(), *place_normals = place_normals_c.data_ptr<double>();
  at::Tensor out = at::zeros({S}, points_c.options());
  double* best = out.data_ptr<double>();
  if (S == 0 || C == 0) return out;

  // Cubes over the places: the longest axis cut into 4 cbrt(C / 16) (25 for 4,096 places), at most 64.
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<double>::infinity(), hi[a] = -lo[a];
    for (int64_t c = 0; c < C; ++c) lo[a] = std::min(lo[a], places[3 * c + a]), hi[a] = std::max(hi[a], places[3 * c + a]);
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-9});
  const double cell = std::max(extent / 64.0, extent / std::max(1.0, std::cbrt((double)C / 16.0)) / 4.0);
  int64_t dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = (int64_t)std::floor((hi[a] - lo[a]) / cell) + 1;
  auto cube = [&](const double* p, int a) {
    return std::min(dims[a] - 1, std::max<int64_t>(0, (int64_t)std::floor((p[a] - lo[a]) / cell)));
  };
  const int64_t cells = dims[0] * dims[1] * dims[2];
  std::vector<int64_t> start(cells + 1, 0), order(C), key(C);
  for (int64_t c = 0; c < C; ++c) {
    const double* p = places + 3 * c;
    key[c] = (cube(p, 0) * dims[1] + cube(p, 1)) * dims[2] + cube(p, 2);
    ++start[key[c] + 1];
  }
  for (int64_t k = 0; k < cells; ++k) start[k + 1] += start[k];
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (int64_t c = 0; c < C; ++c) order[fill[key[c]]++] = c;
  }
  const double pi = M_PI;
  const int64_t stride = std::max<int64_t>(1, C / 256);

  at::parallel_for(0, S, 64, [&](int64_t begin, int64_t end) {
    for (int64_t s = begin; s < end; ++s) {
      const double *p = points + 3 * s, *n = normals + 3 * s;
      auto transfer = [&](int64_t c) {
        const double* q = places + 3 * c;
        const double* m = place_normals + 3 * c;
        const double d[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};  // receiver -> light
        const double r2 = std::max(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1e-12);
        const double cos_s = std::max(d[0] * n[0] + d[1] * n[1] + d[2] * n[2], 0.0);
        const double cos_c = std::max(-(d[0] * m[0] + d[1] * m[1] + d[2] * m[2]), 0.0);
        return cos_s * cos_c / (pi * r2 * r2);
      };
      double b = 0.0;
      for (int64_t c = 0; c < C; c += stride) b = std::max(b, transfer(c));
      if (!(b > 0.0)) {  // nothing seen yet: every place
        for (int64_t c = 0; c < C; ++c) b = std::max(b, transfer(c));
        best[s] = b;
        continue;
      }
      // Places beyond this distance give less than b (with a margin for rounding): only the cubes that
      // come nearer are searched.
      const double reach2 = 1.0001 / (pi * b), reach = std::sqrt(reach2);
      int64_t from[3], to[3];
      for (int a = 0; a < 3; ++a) {  // clamped as doubles: a faint b makes the reach astronomically large
        const double top = (double)(dims[a] - 1);
        from[a] = (int64_t)std::min(top, std::max(0.0, std::floor((p[a] - reach - lo[a]) / cell)));
        to[a] = (int64_t)std::max(-1.0, std::min(top, std::floor((p[a] + reach - lo[a]) / cell)));
      }
      auto gap = [&](int a, int64_t i) {  // distance along axis a from p to cube i's slab
        return std::max({lo[a] + i * cell - p[a], p[a] - (lo[a] + (i + 1) * cell), 0.0});
      };
      for (int64_t x = from[0]; x <= to[0]; ++x) {
        const double gx = gap(0, x);
        for (int64_t y = from[1]; y <= to[1]; ++y) {
          const double gy = gap(1, y);
          if (gx * gx + gy * gy > reach2) continue;
          for (int64_t z = from[2]; z <= to[2]; ++z) {
            const double gz = gap(2, z);
            if (gx * gx + gy * gy + gz * gz > reach2) continue;
            const int64_t k = (x * dims[1] + y) * dims[2] + z;
            for (int64_t i = start[k]; i < start[k + 1]; ++i) b = std::max(b, transfer(order[i]));
          }
        }
      }
      best[s] = b;
    }
  });
  return out;
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("best_transfer", &best_transfer_cpu); }

}  // namespace torchlight
