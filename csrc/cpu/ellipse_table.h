// The vote table of the CPU kernels: built once, on first use, from csrc/deformed_ellipse.h.
#pragma once

namespace torchlight {

// [kTableAlphas][kTableWs][4] doubles (see deformed_ellipse.h); thread-safe, about 10 ms to build.
const double* cpu_ellipse_table();

}  // namespace torchlight
