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

  // (vote, texel) candidates: texels whose corners straddle the iso-irradiance contour of a vote.
  //   vote_pos, vote_normal [S, 3], vote_irradiance [S] float32: vote points and their target E_s
  //   vote_plane [S] int64: each vote's own plane (never voted for)
  //   plane_frame [P, 4, 3] float32: origin, u, v, normal of every plane (metres)
  //   plane_grid [P, 4] int64: atlas row0, col0, rows, cols of every plane
  //   plane_allowed [P] bool: planes that may receive votes
  //   texel_mask [H, W] bool: covered texels (only those get votes)
  //   texel (m), power (W): texel size and the standard light's power
  //   contour: "exact" (sign change over the texel's corners), "ellipse" (the paper's deformed ellipse,
  //   eq. 3, from the vote table), "ellipse-fit" (the same, fitted per pair as in §3.3), "cull" (culling
  //   only: no candidates, the pair count; for benchmarks)
  //   returns vote_index [K], texel_index [K] (flat atlas row * W + col), and the number of
  //   (vote, plane) pairs left after culling (int64 scalar)
  m.def("contour_candidates(Tensor vote_pos, Tensor vote_normal, Tensor vote_irradiance, Tensor vote_plane, "
        "Tensor plane_frame, Tensor plane_grid, Tensor plane_allowed, Tensor texel_mask, float texel, float power, "
        "str contour) -> (Tensor, Tensor, Tensor)");

  // The same for a photometric luminaire (csrc/luminaire_math.h): contour="exact" only, every corner within
  // the reach sqrt(power * peak / E_s); c_grid [NC], gamma_grid [NG] degrees and table [NC, NG] cd/lm float64.
  m.def("luminaire_contour_candidates(Tensor vote_pos, Tensor vote_normal, Tensor vote_irradiance, Tensor vote_plane, "
        "Tensor plane_frame, Tensor plane_grid, Tensor plane_allowed, Tensor texel_mask, float texel, float power, "
        "Tensor c_grid, Tensor gamma_grid, Tensor table) -> (Tensor, Tensor, Tensor)");

  // The paper's deformed ellipse (eq. 3) for contours in the normalised frame (csrc/deformed_ellipse.h).
  //   alpha [N] radians in [0, pi): angle between the receiver's normal and the light plane's -normal
  //   ratio [N] in (0, 1): target e_s / brightest e_max
  //   method: "fit" (20 line searches + eq. 8 per entry) or "table" (the vote table, bilinear; entries
  //   outside it are fitted)
  //   returns [N, 4] float64 (a, b, d, y_m), units of the vote point's height
  m.def("deformed_ellipses(Tensor alpha, Tensor ratio, str method) -> Tensor");

  // Dart throwing (CPU only: sampling runs on the host). Candidates are taken in the given order, and each is
  // kept unless an already kept point of its own plane lies closer than the radius (float32 d² < r²).
  //   position [N, 3] float32 (metres), plane [N] int64 >= 0, order [N] int64 a permutation of 0..N-1
  //   returns kept [N] bool
  m.def("poisson_disc(Tensor position, Tensor plane, Tensor order, float radius) -> Tensor");

  // The wall test's core (CPU only: the test runs on the host; torchlight/forward/walls.py): whether plane
  // plane[m] blocks every segment from the box lo[m]..hi[m] to the convex hull of square[m], crossing it
  // steeper than min_cosine within texels that are all solid, both ends clear of it by twice its deviation.
  //   plane [M] int64; lo, hi [M, 3], square [M, 4, 3] float64 metres
  //   origin [P, 3], axes [P, 3, 3] (u, v, n), deviation [P] float64 (inf: blocks nothing)
  //   holes [H + 1, W + 1] int64 summed-area table of texels that are not solid
  //   offset, shape [P, 2] int64 the planes' atlas blocks; texel (m)
  //   returns blocked [M] bool
  m.def("wall_blocks(Tensor plane, Tensor lo, Tensor hi, Tensor square, Tensor origin, Tensor axes, Tensor deviation, "
        "Tensor holes, Tensor offset, Tensor shape, float texel, float min_cosine) -> Tensor");

  // Shadow rays of the forward model (CPU only: rays are traced on the host; torchlight/forward/direct.py):
  // for receiver-light pairs (receiver row[p], light col[p]), each light node's unshadowed share of the
  // irradiance per unit power, and a ray for every node the cosines let light through.
  //   points, normals, starts [N, 3] float32: receivers, their unit normals and their lifted ray starts
  //   light_position, light_normal, u, v [L, 3], size [L] float32: the lights' squares (centre, frame, edge)
  //   gx, gy, weights [K] float32: node coordinates (units of the edge) and quadrature weights
  //   ends [L * K, 3] float32: where node k of light l's rays end (lifted off the light), row l * K + k
  //   row, col [P] int64
  //   returns term [P, K] float32 (w_k cos_s cos_c / (pi r^4), 0 where unlit), rays [R, 6] float32 (start,
  //   end - start) and ray_index [R] int64 (p * K + k), pair by pair, node by node
  m.def("shadow_rays(Tensor points, Tensor normals, Tensor starts, Tensor light_position, Tensor light_normal, "
        "Tensor u, Tensor v, Tensor size, Tensor gx, Tensor gy, Tensor weights, Tensor ends, Tensor row, Tensor col) "
        "-> (Tensor, Tensor, Tensor)");

  // The shadow rays of P receiver-light pairs that each have their own nodes (CPU only; paired_visibility):
  // a ray for every node the transfer (eq. 2, direct.py's transfer) lets light through.
  //   points, normals [P, 3], samples [P, K, 3] (the nodes), light_normal [P, 3] float32
  //   returns rays [R, 6] float32 (start and end lifted surface_offset m off their surfaces; start,
  //   end - start) and ray_index [R] int64 (p * K + k), pair by pair, node by node
  m.def("paired_rays(Tensor points, Tensor normals, Tensor samples, Tensor light_normal, float surface_offset) -> "
        "(Tensor, Tensor)");

  // The most irradiance per unit power a Lambertian light (eq. 2, no shadows) gives each receiver from any
  // of C places (CPU only; torchlight/inverse/standard_power.py's reach), searching only places near enough.
  //   points, normals [S, 3], places, place_normals [C, 3] float64; returns [S] float64 (0: none lights it)
  m.def("best_transfer(Tensor points, Tensor normals, Tensor places, Tensor place_normals) -> Tensor");

  // The numbers of columns `columns` of a plain CSV body (CPU only; torchlight/intent/targets.py): rows of
  // `width` cells, each a decimal number, "nan" or empty (NaN); empty lines skipped.
  //   text [N] uint8 (UTF-8, no header); returns values [R, len(columns)] float64 and ok (bool scalar):
  //   false where the body is not of that plain form (then values is empty and the caller reads it otherwise)
  m.def("csv_numbers(Tensor text, int[] columns, int width) -> (Tensor, Tensor)");
}
