// CPU kernels of torchlight::shadow_rays: for (receiver, light) pairs, each light's quadrature nodes'
// share of its irradiance at the receiver (unshadowed), and the shadow rays of the nodes that can light
// it (torchlight/forward/direct.py, _traced_pairs, explains the geometry); and of torchlight::paired_rays,
// the same rays for pairs that each have their own light's nodes (direct.py's paired_visibility).
//
// The forward model asks this of millions of (pair, node) rows per locate and report; in torch it was
// some twenty [pairs, nodes] tensors and two gathers of ray ends per chunk, costing more than tracing.
// The arithmetic is float32 in the order of the torch expressions it replaces.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace torchlight {

namespace {

inline float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void check_float(const at::Tensor& t, const char* name, std::initializer_list<int64_t> shape) {
  TORCH_CHECK(t.scalar_type() == at::kFloat && t.device().is_cpu(), "shadow rays: ", name, " must be float32 on the CPU");
  TORCH_CHECK(t.dim() == (int64_t)shape.size(), "shadow rays: ", name, " has the wrong number of dimensions");
  int64_t d = 0;
  for (int64_t size : shape) {
    TORCH_CHECK(size < 0 || t.size(d) == size, "shadow rays: ", name, " has size ", t.size(d), " in dimension ", d,
                ", expected ", size);
    ++d;
  }
}

}  // namespace

std::tuple<at::Tensor, at::Tensor, at::Tensor> shadow_rays_cpu(
    const at::Tensor& points_in, const at::Tensor& normals_in, const at::Tensor& starts_in,
    const at::Tensor& light_position_in, const at::Tensor& light_normal_in, const at::Tensor& u_in,
    const at::Tensor& v_in, const at::Tensor& size_in, const at::Tensor& gx_in, const at::Tensor& gy_in,
    const at::Tensor& weights_in, const at::Tensor& ends_in, const at::Tensor& row_in, const at::Tensor& col_in) {
  const int64_t N = points_in.size(0), L = light_position_in.size(0), K = gx_in.size(0), P = row_in.size(0);
  check_float(points_in, "points", {-1, 3});
  check_float(normals_in, "normals", {N, 3});
  check_float(starts_in, "starts", {N, 3});
  check_float(light_position_in, "light_position", {-1, 3});
  check_float(light_normal_in, "light_normal", {L, 3});
  check_float(u_in, "u", {L, 3});
  check_float(v_in, "v", {L, 3});
  check_float(size_in, "size", {L});
  check_float(gx_in, "gx", {-1});
  check_float(gy_in, "gy", {K});
  check_float(weights_in, "weights", {K});
  check_float(ends_in, "ends", {L * K, 3});
  TORCH_CHECK(row_in.scalar_type() == at::kLong && col_in.scalar_type() == at::kLong && row_in.dim() == 1 &&
                  col_in.dim() == 1 && col_in.size(0) == P && row_in.device().is_cpu() && col_in.device().is_cpu(),
              "shadow_rays: row and col must be int64 [P] on the CPU");
  const at::Tensor points_c = points_in.contiguous(), normals_c = normals_in.contiguous(),
                   starts_c = starts_in.contiguous(), position_c = light_position_in.contiguous(),
                   light_normal_c = light_normal_in.contiguous(), u_c = u_in.contiguous(), v_c = v_in.contiguous(),
                   size_c = size_in.contiguous(), gx_c = gx_in.contiguous(), gy_c = gy_in.contiguous(),
                   weights_c = weights_in.contiguous(), ends_c = ends_in.contiguous(), row_c = row_in.contiguous(),
                   col_c = col_in.contiguous();
  const int64_t *row = row_c.data_ptr<int64_t>(), *col = col_c.data_ptr<int64_t>();
  if (P > 0) {
    TORCH_CHECK(row_c.min().item<int64_t>() >= 0 && row_c.max().item<int64_t>() < N, "shadow_rays: row outside 0..",
                N - 1);
    TORCH_CHECK(col_c.min().item<int64_t>() >= 0 && col_c.max().item<int64_t>() < L, "shadow_rays: col outside 0..",
                L - 1);
  }
  const float *points = points_c.data_ptr<float>(), *normals = normals_c.data_ptr<float>(),
              *starts = starts_c.data_ptr<float>(), *position = position_c.data_ptr<float>(),
              *light_normal = light_normal_c.data_ptr<float>(), *u = u_c.data_ptr<float>(), *v = v_c.data_ptr<float>(),
              *size = size_c.data_ptr<float>(), *gx = gx_c.data_ptr<float>(), *gy = gy_c.data_ptr<float>(),
              *weights = weights_c.data_ptr<float>(), *ends = ends_c.data_ptr<float>();

  at::Tensor term = at::empty({P, K}, points_c.options());
  float* t = term.data_ptr<float>();
  // Which nodes the cosines let light through (a lit node's term may still underflow to 0), and per pair
  // their count, then (prefix sums) the pair's first ray.
  std::vector<uint8_t> on(P * K);
  std::vector<int64_t> first(P + 1, 0);
  const float pi = (float)M_PI;
  std::vector<float> node_sq(K);
  for (int64_t k = 0; k < K; ++k) node_sq[k] = gx[k] * gx[k] + gy[k] * gy[k];

  at::parallel_for(0, P, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t q = begin; q < end; ++q) {
      const float* s = points + 3 * row[q];
      const float* n = normals + 3 * row[q];
      const int64_t l = col[q];
      const float* c = position + 3 * l;
      // Relative to the light's centre: receiver p, node q' = size (gx u + gy v) in the light's plane.
      const float p[3] = {s[0] - c[0], s[1] - c[1], s[2] - c[2]};
      const float sl = size[l], qq_scale = sl * sl;
      const float pu = dot3(p, u + 3 * l), pv = dot3(p, v + 3 * l);
      const float nu = dot3(n, u + 3 * l), nv = dot3(n, v + 3 * l);
      const float pp = dot3(p, p), np = dot3(n, p);
      const float cos_c = std::max(dot3(p, light_normal + 3 * l), 0.0f);
      int64_t count = 0;
      for (int64_t k = 0; k < K; ++k) {
        const float pq = sl * (pu * gx[k] + pv * gy[k]);
        const float nq = sl * (nu * gx[k] + nv * gy[k]);
        const float r2 = std::max(pp - 2.0f * pq + qq_scale * node_sq[k], 1e-12f);
        const float cos_s = std::max(nq - np, 0.0f);
        const bool lit = cos_s > 0.0f && cos_c > 0.0f;
        on[q * K + k] = lit;
        t[q * K + k] = lit ? cos_s * cos_c / (pi * r2 * r2) * weights[k] : 0.0f;
        count += lit;
      }
      first[q + 1] = count;
    }
  });
  for (int64_t q = 0; q < P; ++q) first[q + 1] += first[q];
  const int64_t R = first[P];
  at::Tensor rays = at::empty({R, 6}, points_c.options());
  at::Tensor ray_index = at::empty({R}, row_c.options());
  float* ray = rays.data_ptr<float>();
  int64_t* index = ray_index.data_ptr<int64_t>();
  at::parallel_for(0, P, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t q = begin; q < end; ++q) {
      const float* a = starts + 3 * row[q];
      const float* node = ends + 3 * col[q] * K;
      int64_t r = first[q];
      for (int64_t k = 0; k < K; ++k) {
        if (!on[q * K + k]) continue;
        // Directions are not normalised: t in [0, 1] spans exactly the segment.
        float* out = ray + 6 * r;
        out[0] = a[0], out[1] = a[1], out[2] = a[2];
        out[3] = node[3 * k] - a[0], out[4] = node[3 * k + 1] - a[1], out[5] = node[3 * k + 2] - a[2];
        index[r++] = q * K + k;
      }
    }
  });
  return {term, rays, ray_index};
}

std::tuple<at::Tensor, at::Tensor> paired_rays_cpu(const at::Tensor& points_in, const at::Tensor& normals_in,
                                                   const at::Tensor& samples_in, const at::Tensor& light_normal_in,
                                                   double surface_offset) {
  const int64_t P = points_in.size(0), K = samples_in.size(1);
  check_float(points_in, "points", {-1, 3});
  check_float(normals_in, "normals", {P, 3});
  check_float(samples_in, "samples", {P, -1, 3});
  check_float(light_normal_in, "light_normal", {P, 3});
  const at::Tensor points_c = points_in.contiguous(), normals_c = normals_in.contiguous(),
                   samples_c = samples_in.contiguous(), light_normal_c = light_normal_in.contiguous();
  const float *points = points_c.data_ptr<float>(), *normals = normals_c.data_ptr<float>(),
              *samples = samples_c.data_ptr<float>(), *light_normal = light_normal_c.data_ptr<float>();
  const float pi = (float)M_PI, offset = (float)surface_offset;
  std::vector<uint8_t> on(P * K);
  std::vector<int64_t> first(P + 1, 0);
  at::parallel_for(0, P, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t q = begin; q < end; ++q) {
      const float *p = points + 3 * q, *n = normals + 3 * q, *c = light_normal + 3 * q;
      int64_t count = 0;
      for (int64_t k = 0; k < K; ++k) {
        // transfer(sample - p, n, light normal) > 0, as torch evaluates it.
        const float* s = samples + 3 * (q * K + k);
        const float d[3] = {s[0] - p[0], s[1] - p[1], s[2] - p[2]};
        const float r2 = std::max(dot3(d, d), 1e-12f);
        const float cos_s = std::max(dot3(d, n), 0.0f);
        const float cos_c = std::max(-dot3(d, c), 0.0f);
        const bool lit = cos_s * cos_c / (pi * r2 * r2) > 0.0f;
        on[q * K + k] = lit;
        count += lit;
      }
      first[q + 1] = count;
    }
  });
  for (int64_t q = 0; q < P; ++q) first[q + 1] += first[q];
  const int64_t R = first[P];
  at::Tensor rays = at::empty({R, 6}, points_c.options());
  at::Tensor ray_index = at::empty({R}, points_c.options().dtype(at::kLong));
  float* ray = rays.data_ptr<float>();
  int64_t* index = ray_index.data_ptr<int64_t>();
  at::parallel_for(0, P, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t q = begin; q < end; ++q) {
      const float *p = points + 3 * q, *n = normals + 3 * q, *c = light_normal + 3 * q;
      // Both ends lifted off their surfaces (start p + offset n, end the node + offset times the light's normal).
      const float a[3] = {p[0] + offset * n[0], p[1] + offset * n[1], p[2] + offset * n[2]};
      int64_t r = first[q];
      for (int64_t k = 0; k < K; ++k) {
        if (!on[q * K + k]) continue;
        const float* s = samples + 3 * (q * K + k);
        const float e[3] = {s[0] + offset * c[0], s[1] + offset * c[1], s[2] + offset * c[2]};
        float* out = ray + 6 * r;
        out[0] = a[0], out[1] = a[1], out[2] = a[2];
        out[3] = e[0] - a[0], out[4] = e[1] - a[1], out[5] = e[2] - a[2];
        index[r++] = q * K + k;
      }
    }
  });
  return {rays, ray_index};
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) {
  m.impl("shadow_rays", &shadow_rays_cpu);
  m.impl("paired_rays", &paired_rays_cpu);
}

}  // namespace torchlight
