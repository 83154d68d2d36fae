// Torch glue of the deformed-ellipse CUDA kernels: checks inputs, keeps one vote table per device.
#include <c10/cuda/CUDAStream.h>
#include <c10/cuda/CUDAException.h>
#include <c10/cuda/CUDAGuard.h>
#include <torch/library.h>
#include <ATen/ATen.h>

#include <cmath>
#include <map>
#include <mutex>
#include <string>

#include "cuda/ellipse_kernel.h"
#include "deformed_ellipse.h"

namespace torchlight {

// The vote table on `device`, built there by one kernel launch on first use.
const double* cuda_ellipse_table(const c10::Device& device) {
  static std::mutex mutex;
  static std::map<int, at::Tensor> tables;
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = tables.find(device.index());
  if (it == tables.end()) {
    at::Tensor table = at::empty({kTableAlphas * kTableWs * 4}, at::TensorOptions().dtype(at::kDouble).device(device));
    C10_CUDA_CHECK(launch_build_ellipse_table(table.data_ptr<double>(), c10::cuda::getCurrentCUDAStream()));
    C10_CUDA_KERNEL_LAUNCH_CHECK();
    it = tables.emplace(device.index(), table).first;
  }
  return it->second.data_ptr<double>();
}

at::Tensor deformed_ellipses_cuda(const at::Tensor& alpha_in, const at::Tensor& ratio_in, c10::string_view method_in) {
  const std::string method(method_in);
  TORCH_CHECK(method == "fit" || method == "table", "deformed_ellipses: method must be 'fit' or 'table', got '",
              method, "'");
  TORCH_CHECK(alpha_in.dim() == 1 && ratio_in.dim() == 1 && alpha_in.size(0) == ratio_in.size(0),
              "deformed_ellipses: alpha and ratio must be [N] tensors of the same length");
  TORCH_CHECK(alpha_in.is_cuda() && ratio_in.is_cuda() && alpha_in.device() == ratio_in.device(),
              "deformed_ellipses: inputs must be on one cuda device");
  const c10::cuda::CUDAGuard guard(alpha_in.device());
  const at::Tensor alpha = alpha_in.to(at::kDouble).contiguous(), ratio = ratio_in.to(at::kDouble).contiguous();
  TORCH_CHECK(((alpha >= 0.0) & (alpha < M_PI)).all().item<bool>(), "deformed_ellipses: alpha outside [0, pi)");
  TORCH_CHECK(((ratio > 0.0) & (ratio < 1.0)).all().item<bool>(), "deformed_ellipses: ratio outside (0, 1)");
  const double* table = method == "table" ? cuda_ellipse_table(alpha.device()) : nullptr;
  at::Tensor out = at::empty({alpha.size(0), 4}, alpha.options());
  C10_CUDA_CHECK(launch_deformed_ellipses(alpha.data_ptr<double>(), ratio.data_ptr<double>(), table, alpha.size(0),
                                          out.data_ptr<double>(), c10::cuda::getCurrentCUDAStream()));
  C10_CUDA_KERNEL_LAUNCH_CHECK();
  return out;
}

TORCH_LIBRARY_IMPL(torchlight, CUDA, m) { m.impl("deformed_ellipses", &deformed_ellipses_cuda); }

}  // namespace torchlight
