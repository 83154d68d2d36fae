// CPU kernel of torchlight::nearest_samples: the k nearest samples of every query (squared Euclidean
// distance over all D coordinates), searched in a grid of cubes over the first three (positions).
//
// A calculation grid's samples lie on surfaces a texel or so apart and the queries (vote points, texel
// centres) among them: a query's neighbours are in its own cube and the next ones. Cubes are searched in
// rings of growing Chebyshev distance until the k-th distance found is below what any unsearched cube
// can hold (a sample r rings out is more than r cube edges away in position alone). Ties are broken by
// sample index, so the answer does not depend on the order of a search.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace torchlight {

namespace {

// Squared distance summed as nanoflann's L2 adaptor sums it (groups of four, then one by one), so the
// distances are those a k-d tree over the same floats reports.
inline float squared_distance(const float* a, const float* b, int64_t D) {
  float result = 0.0f;
  int64_t d = 0;
  for (; d + 4 <= D; d += 4) {
    const float d0 = a[d] - b[d], d1 = a[d + 1] - b[d + 1], d2 = a[d + 2] - b[d + 2], d3 = a[d + 3] - b[d + 3];
    result += d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3;
  }
  for (; d < D; ++d) {
    const float d0 = a[d] - b[d];
    result += d0 * d0;
  }
  return result;
}

}  // namespace

std::tuple<at::Tensor, at::Tensor> nearest_samples_cpu(const at::Tensor& samples_in, const at::Tensor& queries_in,
                                                       int64_t k, double cell) {
  TORCH_CHECK(samples_in.scalar_type() == at::kFloat && queries_in.scalar_type() == at::kFloat &&
                  samples_in.device().is_cpu() && queries_in.device().is_cpu(),
              "nearest_samples: samples and queries must be float32 on the CPU");
  TORCH_CHECK(samples_in.dim() == 2 && queries_in.dim() == 2 && samples_in.size(1) >= 3 &&
                  queries_in.size(1) == samples_in.size(1),
              "nearest_samples: samples [M, D] and queries [N, D] with the same D >= 3 expected");
  const int64_t M = samples_in.size(0), N = queries_in.size(0), D = samples_in.size(1);
  TORCH_CHECK(k >= 1 && k <= M, "nearest_samples: k must be in 1..", M, ", got ", k);
  TORCH_CHECK(std::isfinite(cell) && cell > 0, "nearest_samples: cell must be a positive size");
  const at::Tensor samples_c = samples_in.contiguous(), queries_c = queries_in.contiguous();
  const float *samples = samples_c.data_ptr<float>(), *queries = queries_c.data_ptr<float>();
  TORCH_CHECK(at::isfinite(samples_c).all().item<bool>() && at::isfinite(queries_c).all().item<bool>(),
              "nearest_samples: samples and queries must be finite");

  // The grid: cubes of edge `cell` over the samples' box, counting-sorted.
  double lo[3], span[3];
  int64_t dims[3];
  for (int a = 0; a < 3; ++a) {
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    for (int64_t m = 0; m < M; ++m) {
      mn = std::min(mn, (double)samples[m * D + a]);
      mx = std::max(mx, (double)samples[m * D + a]);
    }
    lo[a] = mn;
    span[a] = mx - mn;
    dims[a] = (int64_t)std::floor(span[a] / cell) + 1;
  }
  const int64_t cells = dims[0] * dims[1] * dims[2];
  TORCH_CHECK(cells <= (int64_t)1 << 26, "nearest_samples: ", cells, " cubes of ", cell, " m; give a larger cell");
  auto cube = [&](const float* p, int a) { return (int64_t)std::floor(((double)p[a] - lo[a]) / cell); };
  std::vector<int64_t> start(cells + 1, 0), order(M);
  std::vector<int64_t> key(M);
  for (int64_t m = 0; m < M; ++m) {
    const float* p = samples + m * D;
    const int64_t c0 = std::min(dims[0] - 1, cube(p, 0)), c1 = std::min(dims[1] - 1, cube(p, 1)),
                  c2 = std::min(dims[2] - 1, cube(p, 2));
    key[m] = (c0 * dims[1] + c1) * dims[2] + c2;
    ++start[key[m] + 1];
  }
  for (int64_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (int64_t m = 0; m < M; ++m) order[fill[key[m]]++] = m;  // by cube, then index
  }

  at::Tensor index = at::empty({N, k}, samples_c.options().dtype(at::kLong));
  at::Tensor distance = at::empty({N, k}, samples_c.options());
  int64_t* out_index = index.data_ptr<int64_t>();
  float* out_distance = distance.data_ptr<float>();
  at::parallel_for(0, N, 256, [&](int64_t begin, int64_t end) {
    std::vector<float> best_d(k);
    std::vector<int64_t> best_i(k);
    for (int64_t n = begin; n < end; ++n) {
      const float* q = queries + n * D;
      int64_t qc[3];
      for (int a = 0; a < 3; ++a) qc[a] = cube(q, a);
      int64_t found = 0;
      auto offer = [&](int64_t m) {
        const float d = squared_distance(q, samples + m * D, D);
        if (found == k && !(d < best_d[k - 1] || (d == best_d[k - 1] && m < best_i[k - 1]))) return;
        int64_t at_ = found < k ? found++ : k - 1;
        while (at_ > 0 && (d < best_d[at_ - 1] || (d == best_d[at_ - 1] && m < best_i[at_ - 1]))) {
          best_d[at_] = best_d[at_ - 1];
          best_i[at_] = best_i[at_ - 1];
          --at_;
        }
        best_d[at_] = d;
        best_i[at_] = m;
      };
      auto visit = [&](int64_t c0, int64_t c1, int64_t c2) {
        const int64_t c = (c0 * dims[1] + c1) * dims[2] + c2;
        for (int64_t s = start[c]; s < start[c + 1]; ++s) offer(order[s]);
      };
      // Rings of cubes at Chebyshev distance r from the query's own (which may lie outside the grid).
      int64_t last = 0;
      for (int a = 0; a < 3; ++a) last = std::max(last, std::max(qc[a], dims[a] - 1 - qc[a]));
      for (int64_t r = 0; r <= last; ++r) {
        const int64_t x0 = std::max<int64_t>(0, qc[0] - r), x1 = std::min(dims[0] - 1, qc[0] + r);
        const int64_t y0 = std::max<int64_t>(0, qc[1] - r), y1 = std::min(dims[1] - 1, qc[1] + r);
        for (int64_t x = x0; x <= x1; ++x) {
          for (int64_t y = y0; y <= y1; ++y) {
            const bool side = std::abs(x - qc[0]) == r || std::abs(y - qc[1]) == r;
            if (side) {
              for (int64_t z = std::max<int64_t>(0, qc[2] - r); z <= std::min(dims[2] - 1, qc[2] + r); ++z) visit(x, y, z);
            } else {  // inside the ring's square: its top and bottom cubes only
              if (qc[2] - r >= 0 && qc[2] - r < dims[2]) visit(x, y, qc[2] - r);
              if (r > 0 && qc[2] + r >= 0 && qc[2] + r < dims[2]) visit(x, y, qc[2] + r);
            }
          }
        }
        // A sample in a cube beyond ring r is over r cube edges from the query in position alone; the
        // margin covers float32's rounding of the distances.
        const double reach = r * cell * (1.0 - 1e-4);
        if (found == k && (double)best_d[k - 1] < reach * reach) break;
      }
      for (int64_t j = 0; j < k; ++j) {
        out_index[n * k + j] = best_i[j];
        out_distance[n * k + j] = best_d[j];
      }
    }
  });
  return {index, distance};
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("nearest_samples", &nearest_samples_cpu); }

}  // namespace torchlight
