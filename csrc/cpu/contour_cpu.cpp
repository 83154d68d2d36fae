// CPU kernel of torchlight::contour_candidates: the (vote, texel) pairs on exact iso-irradiance contours.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "contour_math.h"

namespace torchlight {

namespace {

void check_float(const at::Tensor& t, const char* name, std::initializer_list<int64_t> shape) {
  TORCH_CHECK(t.scalar_type() == at::kFloat, "contour_candidates: ", name, " must be float32, got ", t.scalar_type());
  TORCH_CHECK(t.dim() == (int64_t)shape.size(), "contour_candidates: ", name, " has ", t.dim(), " dims, expected ",
              shape.size());
  int64_t k = 0;
  for (int64_t n : shape) {
    TORCH_CHECK(n < 0 || t.size(k) == n, "contour_candidates: ", name, " has shape ", t.sizes(), ", dim ", k,
                " must be ", n);
    ++k;
  }
}

}  // namespace

void check_contour_inputs(const at::Tensor& vote_pos, const at::Tensor& vote_normal, const at::Tensor& vote_irradiance,
                          const at::Tensor& pair_vote, const at::Tensor& pair_plane, const at::Tensor& plane_frame,
                          const at::Tensor& plane_grid, const at::Tensor& texel_mask, double texel, double power,
                          const std::string& contour, c10::DeviceType device) {
  const int64_t S = vote_pos.size(0), P = plane_frame.size(0);
  check_float(vote_pos, "vote_pos", {-1, 3});
  check_float(vote_normal, "vote_normal", {S, 3});
  check_float(vote_irradiance, "vote_irradiance", {S});
  check_float(plane_frame, "plane_frame", {-1, 4, 3});
  TORCH_CHECK(pair_vote.scalar_type() == at::kLong && pair_plane.scalar_type() == at::kLong && pair_vote.dim() == 1 &&
                  pair_plane.sizes() == pair_vote.sizes(),
              "contour_candidates: pair_vote and pair_plane must be int64 [M]");
  TORCH_CHECK(plane_grid.scalar_type() == at::kLong && plane_grid.dim() == 2 && plane_grid.size(0) == P &&
                  plane_grid.size(1) == 4,
              "contour_candidates: plane_grid must be int64 [P, 4] (row0, col0, rows, cols)");
  TORCH_CHECK(texel_mask.scalar_type() == at::kBool && texel_mask.dim() == 2, "contour_candidates: texel_mask must be bool [H, W]");
  TORCH_CHECK(texel > 0 && power > 0, "contour_candidates: texel and power must be positive");
  TORCH_CHECK(contour == "exact", "contour_candidates: contour='", contour,
              "' is not implemented; available: 'exact'");
  for (const at::Tensor* t : {&vote_pos, &vote_normal, &vote_irradiance, &pair_vote, &pair_plane, &plane_frame,
                              &plane_grid, &texel_mask}) {
    TORCH_CHECK(t->device().type() == device, "contour_candidates: all inputs must be on ", device);
  }
  (void)S;
}

std::tuple<at::Tensor, at::Tensor> contour_candidates_cpu(const at::Tensor& vote_pos_in, const at::Tensor& vote_normal_in,
                                                          const at::Tensor& vote_irradiance_in, const at::Tensor& pair_vote_in,
                                                          const at::Tensor& pair_plane_in, const at::Tensor& plane_frame_in,
                                                          const at::Tensor& plane_grid_in, const at::Tensor& texel_mask_in,
                                                          double texel, double power, c10::string_view contour) {
  check_contour_inputs(vote_pos_in, vote_normal_in, vote_irradiance_in, pair_vote_in, pair_plane_in, plane_frame_in,
                       plane_grid_in, texel_mask_in, texel, power, std::string(contour), c10::DeviceType::CPU);
  const at::Tensor vote_pos = vote_pos_in.contiguous(), vote_normal = vote_normal_in.contiguous();
  const at::Tensor vote_irr = vote_irradiance_in.contiguous(), pair_vote = pair_vote_in.contiguous();
  const at::Tensor pair_plane = pair_plane_in.contiguous(), plane_frame = plane_frame_in.contiguous();
  const at::Tensor plane_grid = plane_grid_in.contiguous(), texel_mask = texel_mask_in.contiguous();
  const int64_t M = pair_vote.size(0), S = vote_pos.size(0), P = plane_frame.size(0);
  const int64_t W = texel_mask.size(1);
  const float* pos = vote_pos.data_ptr<float>();
  const float* nrm = vote_normal.data_ptr<float>();
  const float* irr = vote_irr.data_ptr<float>();
  const int64_t* pv = pair_vote.data_ptr<int64_t>();
  const int64_t* pp = pair_plane.data_ptr<int64_t>();
  const float* frame = plane_frame.data_ptr<float>();
  const int64_t* grid = plane_grid.data_ptr<int64_t>();
  const bool* mask = texel_mask.data_ptr<bool>();

  // Fixed blocks of pairs, each with its own output, concatenated in block order: the result does not
  // depend on the number of threads.
  const int64_t block = 256;
  const int64_t blocks = (M + block - 1) / block;
  std::vector<std::vector<int64_t>> out_pair(blocks), out_texel(blocks);
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    std::vector<double> corner;  // corner values of one pair's bounding box
    for (int64_t b = b0; b < b1; ++b) {
      for (int64_t m = b * block; m < std::min(M, (b + 1) * block); ++m) {
        const int64_t sv = pv[m], p = pp[m];
        TORCH_CHECK(sv >= 0 && sv < S && p >= 0 && p < P, "contour_candidates: pair ", m, " refers to vote ", sv,
                    " / plane ", p, " out of range");
        const Vec3 s = make_vec3(pos + 3 * sv), n_s = make_vec3(nrm + 3 * sv);
        const double e_t = irr[sv];
        const float* f = frame + 12 * p;
        const Vec3 origin = make_vec3(f), u = make_vec3(f + 3), v = make_vec3(f + 6), n_c = make_vec3(f + 9);
        const PairFrame pf = pair_frame(s, n_s, e_t, power, origin, u, v, n_c);
        if (!contour_possible(pf)) continue;
        const double radius = contour_radius_bound(pf);
        const int64_t row0 = grid[4 * p], col0 = grid[4 * p + 1], rows = grid[4 * p + 2], cols = grid[4 * p + 3];
        int64_t i0, i1, j0, j1;
        corner_range(pf.foot_x, radius, texel, cols, &i0, &i1);
        corner_range(pf.foot_y, radius, texel, rows, &j0, &j1);
        if (i1 <= i0 || j1 <= j0) continue;
        const int64_t ni = i1 - i0 + 1, nj = j1 - j0 + 1;
        corner.resize(ni * nj);
        for (int64_t j = 0; j < nj; ++j)
          for (int64_t i = 0; i < ni; ++i)
            corner[j * ni + i] = contour_value(s, n_s, e_t, power, origin, u, v, n_c, (i0 + i) * texel, (j0 + j) * texel);
        for (int64_t j = 0; j + 1 < nj; ++j) {
          for (int64_t i = 0; i + 1 < ni; ++i) {
            const double* c = &corner[j * ni + i];
            if (!sign_changes(c[0], c[1], c[ni], c[ni + 1])) continue;
            const int64_t flat = (row0 + j0 + j) * W + (col0 + i0 + i);
            if (!mask[flat]) continue;
            out_pair[b].push_back(m);
            out_texel[b].push_back(flat);
          }
        }
      }
    }
  });
  int64_t total = 0;
  for (const auto& v : out_pair) total += (int64_t)v.size();
  at::Tensor pair_index = at::empty({total}, pair_vote.options());
  at::Tensor texel_index = at::empty({total}, pair_vote.options());
  int64_t at_ = 0;
  for (int64_t b = 0; b < blocks; ++b) {
    std::copy(out_pair[b].begin(), out_pair[b].end(), pair_index.data_ptr<int64_t>() + at_);
    std::copy(out_texel[b].begin(), out_texel[b].end(), texel_index.data_ptr<int64_t>() + at_);
    at_ += (int64_t)out_pair[b].size();
  }
  return {pair_index, texel_index};
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("contour_candidates", &contour_candidates_cpu); }

}  // namespace torchlight
