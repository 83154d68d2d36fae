// Op schemas of the torchlight library, and the Python module that loads them.
//
// Kernels register themselves per backend (cpu/*.cpp, cuda/*.cu) with TORCH_LIBRARY_IMPL, so the
// dispatcher picks the device and no #ifdef WITH_CUDA is needed anywhere.
#include <Python.h>
#include <torch/library.h>

extern "C" {
// Importing torchlight._C loads this library, which runs the TORCH_LIBRARY registrations below.
PyObject* PyInit__C(void) {
  static struct PyModuleDef module_def = {PyModuleDef_HEAD_INIT, "_C", nullptr, -1, nullptr};
  return PyModule_Create(&module_def);
}
}

TORCH_LIBRARY(torchlight, m) {
  // Covered fraction of every atlas texel by its plane's triangles.
  //   tri_xy [T, 3, 2] float32, atlas texel units (x = column, y = row), triangles grouped by plane
  //   plane_tri_offsets [P + 1] int64, plane p owns triangles [offsets[p], offsets[p + 1])
  //   texel_plane [H, W] int64, owning plane of each texel or -1
  //   returns [H, W] float32 in [0, 1]
  m.def("texel_coverage(Tensor tri_xy, Tensor plane_tri_offsets, Tensor texel_plane) -> Tensor");
}
