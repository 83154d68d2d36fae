// CPU kernel of torchlight::luminaire_contour_candidates: (vote, texel) pairs on the exact
// iso-illuminance contours of a photometric luminaire (csrc/luminaire_math.h), every corner in reach.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <string>
#include <vector>

#include "cpu/candidates.h"
#include "luminaire_math.h"

namespace torchlight {

void check_contour_inputs(const at::Tensor& vote_pos, const at::Tensor& vote_normal, const at::Tensor& vote_irradiance,
                          const at::Tensor& vote_plane, const at::Tensor& plane_frame, const at::Tensor& plane_grid,
                          const at::Tensor& plane_allowed, const at::Tensor& texel_mask, double texel, double power,
                          const std::string& contour, c10::DeviceType device);

// The luminaire's table: float64 on `device`, c_grid [NC] and gamma_grid [NG] (at least 2 angles each),
// table [NC, NG]. The CUDA glue checks with it too.
void check_luminaire_table(const at::Tensor& c_grid, const at::Tensor& gamma_grid, const at::Tensor& table,
                           c10::DeviceType device) {
  for (const at::Tensor* t : {&c_grid, &gamma_grid, &table}) {
    TORCH_CHECK(t->scalar_type() == at::kDouble && t->device().type() == device,
                "luminaire_contour_candidates: c_grid, gamma_grid and table must be float64 on ", device);
  }
  TORCH_CHECK(c_grid.dim() == 1 && gamma_grid.dim() == 1 && c_grid.size(0) >= 2 && gamma_grid.size(0) >= 2,
              "luminaire_contour_candidates: c_grid [NC] and gamma_grid [NG] need at least 2 angles each");
  TORCH_CHECK(table.dim() == 2 && table.size(0) == c_grid.size(0) && table.size(1) == gamma_grid.size(0),
              "luminaire_contour_candidates: table must be [NC, NG]");
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> luminaire_contour_candidates_cpu(
    const at::Tensor& vote_pos_in, const at::Tensor& vote_normal_in, const at::Tensor& vote_irradiance_in,
    const at::Tensor& vote_plane_in, const at::Tensor& plane_frame_in, const at::Tensor& plane_grid_in,
    const at::Tensor& plane_allowed_in, const at::Tensor& texel_mask_in, double texel, double power,
    const at::Tensor& c_grid_in, const at::Tensor& gamma_grid_in, const at::Tensor& table_in) {
  check_contour_inputs(vote_pos_in, vote_normal_in, vote_irradiance_in, vote_plane_in, plane_frame_in, plane_grid_in,
                       plane_allowed_in, texel_mask_in, texel, power, "exact", c10::DeviceType::CPU);
  check_luminaire_table(c_grid_in, gamma_grid_in, table_in, c10::DeviceType::CPU);
  const at::Tensor vote_pos = vote_pos_in.contiguous(), vote_normal = vote_normal_in.contiguous();
  const at::Tensor vote_irr = vote_irradiance_in.contiguous(), vote_plane = vote_plane_in.contiguous();
  const at::Tensor plane_frame = plane_frame_in.contiguous(), plane_grid = plane_grid_in.contiguous();
  const at::Tensor plane_allowed = plane_allowed_in.contiguous(), texel_mask = texel_mask_in.contiguous();
  const at::Tensor c_grid = c_grid_in.contiguous(), gamma_grid = gamma_grid_in.contiguous(), table = table_in.contiguous();
  const bool symmetric = table.eq(table.narrow(0, 0, 1)).all().item<bool>();
  PhotometricTable t{c_grid.data_ptr<double>(), gamma_grid.data_ptr<double>(), table.data_ptr<double>(),
                     c_grid.size(0), gamma_grid.size(0), table.max().item<double>(), symmetric};
  // The envelope over gamma (luminaire_math.h), where the table spans gamma 0..90.
  const int64_t NG = gamma_grid.size(0);
  const double* g = gamma_grid.data_ptr<double>();
  std::vector<double> envelope;
  if (g[0] <= 0.0 && g[NG - 1] >= 90.0) {
    const at::Tensor column_max = std::get<0>(table.max(0));  // [NG]: the largest at each gamma
    const double* m = column_max.data_ptr<double>();
    envelope.assign(m, m + NG);
    for (int64_t j = NG - 2; j >= 0; --j) envelope[j] = std::max(envelope[j], envelope[j + 1]);
    t.envelope = envelope.data();
  }
  const int64_t S = vote_pos.size(0), P = plane_frame.size(0), W = texel_mask.size(1);
  const VoteInputs in{vote_pos.data_ptr<float>(), vote_normal.data_ptr<float>(), vote_irr.data_ptr<float>(),
                      vote_plane.data_ptr<int64_t>(), plane_frame.data_ptr<float>(), plane_grid.data_ptr<int64_t>(),
                      plane_allowed.data_ptr<bool>(), S, P};
  const bool* mask = texel_mask.data_ptr<bool>();
  const int64_t blocks = (S + kVoteBlock - 1) / kVoteBlock;
  std::vector<std::vector<int64_t>> out_vote(blocks), out_texel(blocks);
  std::vector<int64_t> out_pairs(blocks, 0);
  struct Scratch {
    std::vector<double> corner;  // corner values of one pair's box
  };
  for_each_pair<Scratch>(in, [&](const VotePair& q, Scratch& scratch) {
    LuminairePair g;
    if (!setup_luminaire_pair(q.s, q.n_s, q.e_target, power, texel, t, q.origin, q.u, q.v, q.n_c, q.rows, q.cols, &g))
      return;
    ++out_pairs[q.block];
    const int64_t ni = g.i1 - g.i0 + 1, nj = g.j1 - g.j0 + 1;
    std::vector<double>& corner = scratch.corner;
    corner.resize(ni * nj);
    for (int64_t j = 0; j < nj; ++j)
      for (int64_t i = 0; i < ni; ++i) corner[j * ni + i] = luminaire_corner_value(g, t, g.i0 + i, g.j0 + j);
    for (int64_t j = 0; j + 1 < nj; ++j) {
      for (int64_t i = 0; i + 1 < ni; ++i) {
        const double* c = &corner[j * ni + i];
        if (!sign_changes(c[0], c[1], c[ni], c[ni + 1])) continue;
        const int64_t flat = (q.row0 + g.j0 + j) * W + (q.col0 + g.i0 + i);
        if (!mask[flat]) continue;
        out_vote[q.block].push_back(q.vote);
        out_texel[q.block].push_back(flat);
      }
    }
  });
  return join_candidates(out_vote, out_texel, out_pairs, vote_plane.options());
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("luminaire_contour_candidates", &luminaire_contour_candidates_cpu); }

}  // namespace torchlight
