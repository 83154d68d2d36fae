// Torch glue of the contour_candidates and luminaire_contour_candidates CUDA kernels: checks inputs, culls and sizes every (vote,
// plane) pair on the GPU, then rasterizes the pairs in ranges of bounded size and keeps the hits.
// Output order is the CPU kernel's: by vote, plane, row, column.
#include <c10/cuda/CUDAException.h>
#include <c10/cuda/CUDAGuard.h>
#include <c10/cuda/CUDAStream.h>
#include <torch/library.h>
#include <ATen/ATen.h>

#include <algorithm>
#include <string>
#include <vector>

#include "cuda/contour_kernel.h"

namespace torchlight {

void check_contour_inputs(const at::Tensor& vote_pos, const at::Tensor& vote_normal, const at::Tensor& vote_irradiance,
                          const at::Tensor& vote_plane, const at::Tensor& plane_frame, const at::Tensor& plane_grid,
                          const at::Tensor& plane_allowed, const at::Tensor& texel_mask, double texel, double power,
                          const std::string& contour, c10::DeviceType device);
const double* cuda_ellipse_table(const c10::Device& device);
void check_luminaire_table(const at::Tensor& c_grid, const at::Tensor& gamma_grid, const at::Tensor& table,
                           c10::DeviceType device);

namespace {
// Elements (box texels or ellipse steps) per rasterization launch: bounds the key buffers (16 B each).
constexpr int64_t kMaxElements = int64_t(1) << 26;
}  // namespace

namespace {

// The inputs' device pointers and sizes into `params` (the mode fields are the caller's).
void fill_params(ContourParams& params, const at::Tensor& vote_pos, const at::Tensor& vote_normal,
                 const at::Tensor& vote_irr, const at::Tensor& vote_plane, const at::Tensor& plane_frame,
                 const at::Tensor& plane_grid, const at::Tensor& plane_allowed, const at::Tensor& texel_mask,
                 double texel, double power) {
  params.vote_pos = vote_pos.data_ptr<float>();
  params.vote_normal = vote_normal.data_ptr<float>();
  params.vote_irradiance = vote_irr.data_ptr<float>();
  params.vote_plane = vote_plane.data_ptr<int64_t>();
  params.plane_frame = plane_frame.data_ptr<float>();
  params.plane_grid = plane_grid.data_ptr<int64_t>();
  params.plane_allowed = plane_allowed.data_ptr<bool>();
  params.texel_mask = texel_mask.data_ptr<bool>();
  params.votes = vote_pos.size(0);
  params.planes = plane_frame.size(0);
  params.width = texel_mask.size(1);
  params.texel = texel;
  params.power = power;
}

// Culls and sizes every pair, then rasterizes them in ranges of bounded size: (vote, texel, kept pairs).
std::tuple<at::Tensor, at::Tensor, at::Tensor> run_contours(const ContourParams& params, const at::Tensor& vote_plane,
                                                           int64_t H, int64_t W, bool cull_only) {
  const bool ellipse = params.ellipse;
  const int64_t P = params.planes;
  const auto i64 = vote_plane.options();
  const cudaStream_t stream = c10::cuda::getCurrentCUDAStream();
  const int64_t pairs = params.votes * P;
  at::Tensor kept = at::empty({pairs}, i64.dtype(at::kChar)), count = at::empty({pairs}, i64);
  at::Tensor ellipses;
  if (ellipse) ellipses = at::empty({pairs * static_cast<int64_t>(pair_ellipse_bytes())}, i64.dtype(at::kByte));
  C10_CUDA_CHECK(launch_setup_pairs(params, kept.data_ptr<int8_t>(), count.data_ptr<int64_t>(),
                                    ellipse ? ellipses.data_ptr() : nullptr, stream));
  C10_CUDA_KERNEL_LAUNCH_CHECK();
  const at::Tensor kept_pairs = kept.sum(at::kLong);
  if (cull_only || pairs == 0) return {at::empty({0}, i64), at::empty({0}, i64), kept_pairs};

  // Running totals of the pairs' elements; on the host, to cut the pairs into bounded ranges.
  at::Tensor offsets = at::zeros({pairs + 1}, i64);
  offsets.slice(0, 1).copy_(count.cumsum(0));
  const at::Tensor host = offsets.cpu();
  const int64_t* off = host.data_ptr<int64_t>();
  std::vector<at::Tensor> votes, texels;
  for (int64_t first = 0; first < pairs;) {
    int64_t last = std::upper_bound(off + first + 1, off + pairs + 1, off[first] + kMaxElements) - off - 1;
    last = std::max(last, first + 1);
    const int64_t elements = off[last] - off[first];
    if (elements > 0) {
      at::Tensor key = at::empty({elements}, i64), pair_of = at::empty({elements}, i64);
      C10_CUDA_CHECK(launch_pair_texels(params, first, last - first, offsets.data_ptr<int64_t>() + first, elements,
                                        ellipse ? ellipses.data_ptr() : nullptr, H * W, key.data_ptr<int64_t>(),
                                        pair_of.data_ptr<int64_t>(), stream));
      C10_CUDA_KERNEL_LAUNCH_CHECK();
      const at::Tensor hit = key >= 0;
      if (ellipse) {
        // Sorted unique (pair, texel) keys: each pair's texels once, in row-major order, as on the CPU.
        const at::Tensor unique = std::get<0>(at::unique_consecutive(std::get<0>(key.masked_select(hit).sort())));
        votes.push_back(unique.div(H * W * P, "floor"));
        texels.push_back(unique.remainder(H * W));
      } else {
        votes.push_back(pair_of.masked_select(hit).div(P, "floor"));
        texels.push_back(key.masked_select(hit));
      }
    }
    first = last;
  }
  if (votes.empty()) return {at::empty({0}, i64), at::empty({0}, i64), kept_pairs};
  return {at::cat(votes), at::cat(texels), kept_pairs};
}

}  // namespace

std::tuple<at::Tensor, at::Tensor, at::Tensor> contour_candidates_cuda(
    const at::Tensor& vote_pos_in, const at::Tensor& vote_normal_in, const at::Tensor& vote_irradiance_in,
    const at::Tensor& vote_plane_in, const at::Tensor& plane_frame_in, const at::Tensor& plane_grid_in,
    const at::Tensor& plane_allowed_in, const at::Tensor& texel_mask_in, double texel, double power,
    c10::string_view contour_in) {
  const std::string contour(contour_in);
  check_contour_inputs(vote_pos_in, vote_normal_in, vote_irradiance_in, vote_plane_in, plane_frame_in, plane_grid_in,
                       plane_allowed_in, texel_mask_in, texel, power, contour, c10::DeviceType::CUDA);
  const c10::cuda::CUDAGuard guard(vote_pos_in.device());
  const at::Tensor vote_pos = vote_pos_in.contiguous(), vote_normal = vote_normal_in.contiguous();
  const at::Tensor vote_irr = vote_irradiance_in.contiguous(), vote_plane = vote_plane_in.contiguous();
  const at::Tensor plane_frame = plane_frame_in.contiguous(), plane_grid = plane_grid_in.contiguous();
  const at::Tensor plane_allowed = plane_allowed_in.contiguous(), texel_mask = texel_mask_in.contiguous();
  ContourParams params;
  fill_params(params, vote_pos, vote_normal, vote_irr, vote_plane, plane_frame, plane_grid, plane_allowed, texel_mask,
              texel, power);
  params.ellipse = contour == "ellipse" || contour == "ellipse-fit";
  params.table = contour == "ellipse" ? cuda_ellipse_table(vote_pos.device()) : nullptr;
  return run_contours(params, vote_plane, texel_mask.size(0), texel_mask.size(1), contour == "cull");
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> luminaire_contour_candidates_cuda(
    const at::Tensor& vote_pos_in, const at::Tensor& vote_normal_in, const at::Tensor& vote_irradiance_in,
    const at::Tensor& vote_plane_in, const at::Tensor& plane_frame_in, const at::Tensor& plane_grid_in,
    const at::Tensor& plane_allowed_in, const at::Tensor& texel_mask_in, double texel, double power,
    const at::Tensor& c_grid_in, const at::Tensor& gamma_grid_in, const at::Tensor& table_in) {
  check_contour_inputs(vote_pos_in, vote_normal_in, vote_irradiance_in, vote_plane_in, plane_frame_in, plane_grid_in,
                       plane_allowed_in, texel_mask_in, texel, power, "exact", c10::DeviceType::CUDA);
  check_luminaire_table(c_grid_in, gamma_grid_in, table_in, c10::DeviceType::CUDA);
  const c10::cuda::CUDAGuard guard(vote_pos_in.device());
  const at::Tensor vote_pos = vote_pos_in.contiguous(), vote_normal = vote_normal_in.contiguous();
  const at::Tensor vote_irr = vote_irradiance_in.contiguous(), vote_plane = vote_plane_in.contiguous();
  const at::Tensor plane_frame = plane_frame_in.contiguous(), plane_grid = plane_grid_in.contiguous();
  const at::Tensor plane_allowed = plane_allowed_in.contiguous(), texel_mask = texel_mask_in.contiguous();
  const at::Tensor c_grid = c_grid_in.contiguous(), gamma_grid = gamma_grid_in.contiguous(), table = table_in.contiguous();
  ContourParams params;
  fill_params(params, vote_pos, vote_normal, vote_irr, vote_plane, plane_frame, plane_grid, plane_allowed, texel_mask,
              texel, power);
  params.ellipse = false;
  params.table = nullptr;
  params.luminaire = true;
  params.lum_c = c_grid.data_ptr<double>();
  params.lum_gamma = gamma_grid.data_ptr<double>();
  params.lum_value = table.data_ptr<double>();
  params.lum_nc = c_grid.size(0);
  params.lum_ng = gamma_grid.size(0);
  params.lum_peak = table.max().item<double>();
  return run_contours(params, vote_plane, texel_mask.size(0), texel_mask.size(1), false);
}

TORCH_LIBRARY_IMPL(torchlight, CUDA, m) {
  m.impl("contour_candidates", &contour_candidates_cuda);
  m.impl("luminaire_contour_candidates", &luminaire_contour_candidates_cuda);
}

}  // namespace torchlight
