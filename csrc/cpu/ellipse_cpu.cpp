// CPU kernel of torchlight::deformed_ellipses, and the CPU vote table.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "cpu/ellipse_table.h"
#include "deformed_ellipse.h"

namespace torchlight {

const double* cpu_ellipse_table() {
  // A function-local static: built by the first caller, race-free (C++11), the same on every thread
  // count since each entry is fitted independently.
  static const std::vector<double> table = [] {
    std::vector<double> t(4 * kTableAlphas * kTableWs);
    at::parallel_for(0, kTableAlphas * kTableWs, 16, [&](int64_t b, int64_t e) {
      for (int64_t n = b; n < e; ++n) build_table_entry((int)(n / kTableWs), (int)(n % kTableWs), t.data());
    });
    return t;
  }();
  return table.data();
}

at::Tensor deformed_ellipses_cpu(const at::Tensor& alpha_in, const at::Tensor& ratio_in, c10::string_view method_in) {
  const std::string method(method_in);
  TORCH_CHECK(method == "fit" || method == "table", "deformed_ellipses: method must be 'fit' or 'table', got '",
              method, "'");
  TORCH_CHECK(alpha_in.dim() == 1 && ratio_in.dim() == 1 && alpha_in.size(0) == ratio_in.size(0),
              "deformed_ellipses: alpha and ratio must be [N] tensors of the same length, got ", alpha_in.sizes(),
              " and ", ratio_in.sizes());
  TORCH_CHECK(alpha_in.device().is_cpu() && ratio_in.device().is_cpu(), "deformed_ellipses: inputs must be on cpu");
  const at::Tensor alpha = alpha_in.to(at::kDouble).contiguous(), ratio = ratio_in.to(at::kDouble).contiguous();
  const int64_t n = alpha.size(0);
  const double* al = alpha.data_ptr<double>();
  const double* ra = ratio.data_ptr<double>();
  for (int64_t i = 0; i < n; ++i) {
    TORCH_CHECK(al[i] >= 0.0 && al[i] < M_PI, "deformed_ellipses: alpha[", i, "] = ", al[i],
                " is outside [0, pi) (radians)");
    TORCH_CHECK(ra[i] > 0.0 && ra[i] < 1.0, "deformed_ellipses: ratio[", i, "] = ", ra[i],
                " is outside (0, 1): the contour is empty or a point");
  }
  const double* table = method == "table" ? cpu_ellipse_table() : nullptr;
  at::Tensor out = at::empty({n, 4}, alpha.options());
  double* o = out.data_ptr<double>();
  at::parallel_for(0, n, 64, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const DeformedEllipse el = table && table_covers(al[i], ra[i]) ? lookup_ellipse(table, al[i], ra[i])
                                                                      : fit_contour_ellipse(al[i], ra[i]);
      o[4 * i] = el.a;
      o[4 * i + 1] = el.b;
      o[4 * i + 2] = el.d;
      o[4 * i + 3] = el.y_m;
    }
  });
  return out;
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("deformed_ellipses", &deformed_ellipses_cpu); }

}  // namespace torchlight
