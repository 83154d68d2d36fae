// CUDA kernels of torchlight::contour_candidates. Includes no torch header: CI compiles it with plain
// nvcc. Culling, the pair geometry, the corner test and the ellipse are csrc/contour_math.h and
// csrc/deformed_ellipse.h, the code the CPU kernel runs, so both mark the same texels.
#include "cuda/contour_kernel.h"
#include "deformed_ellipse.h"
#include "luminaire_math.h"

namespace torchlight {

size_t pair_ellipse_bytes() { return sizeof(PairEllipse); }

namespace {

__device__ bool pair_setup(const ContourParams& p, int64_t t, PairSetup* setup, int64_t* rows, int64_t* cols) {
  const int64_t sv = t / p.planes, pl = t % p.planes;
  const double e_t = p.vote_irradiance[sv];
  if (!(e_t > 0.0) || pl == p.vote_plane[sv] || !p.plane_allowed[pl]) return false;
  const float* f = p.plane_frame + 12 * pl;
  *rows = p.plane_grid[4 * pl + 2];
  *cols = p.plane_grid[4 * pl + 3];
  return setup_pair(make_vec3(p.vote_pos + 3 * sv), make_vec3(p.vote_normal + 3 * sv), e_t, p.power, p.texel,
                    make_vec3(f), make_vec3(f + 3), make_vec3(f + 6), make_vec3(f + 9), *rows, *cols, setup);
}

__device__ PhotometricTable luminaire_table(const ContourParams& p) {
  return PhotometricTable{p.lum_c, p.lum_gamma, p.lum_value, p.lum_nc, p.lum_ng, p.lum_peak};
}

__device__ bool luminaire_setup(const ContourParams& p, int64_t t, LuminairePair* pair) {
  const int64_t sv = t / p.planes, pl = t % p.planes;
  const double e_t = p.vote_irradiance[sv];
  if (!(e_t > 0.0) || pl == p.vote_plane[sv] || !p.plane_allowed[pl]) return false;
  const float* f = p.plane_frame + 12 * pl;
  return setup_luminaire_pair(make_vec3(p.vote_pos + 3 * sv), make_vec3(p.vote_normal + 3 * sv), e_t, p.power, p.texel,
                              luminaire_table(p), make_vec3(f), make_vec3(f + 3), make_vec3(f + 6), make_vec3(f + 9),
                              p.plane_grid[4 * pl + 2], p.plane_grid[4 * pl + 3], pair);
}

// One thread per (vote, plane) pair.
__global__ void setup_pairs_kernel(ContourParams p, int8_t* kept, int64_t* count, PairEllipse* ellipses) {
  const int64_t t = static_cast<int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= p.votes * p.planes) return;
  if (p.luminaire) {
    LuminairePair pair;
    const bool ok = luminaire_setup(p, t, &pair);
    kept[t] = ok ? 1 : 0;
    count[t] = ok ? (pair.i1 - pair.i0) * (pair.j1 - pair.j0) : 0;
    return;
  }
  PairSetup setup;
  int64_t rows, cols;
  if (!pair_setup(p, t, &setup, &rows, &cols)) {
    kept[t] = 0;
    count[t] = 0;
    return;
  }
  kept[t] = 1;
  if (p.ellipse) {
    ellipses[t] = pair_ellipse(setup, p.table, 0.25 * p.texel);
    count[t] = ellipses[t].steps;
  } else {
    count[t] = (setup.i1 - setup.i0) * (setup.j1 - setup.j0);
  }
}

// One thread per element (a box texel, or an ellipse step) of pairs first .. first + n - 1.
__global__ void pair_texels_kernel(ContourParams p, int64_t first, int64_t n, const int64_t* offsets,
                                   const PairEllipse* ellipses, int64_t atlas_texels, int64_t* key, int64_t* pair_of) {
  const int64_t e = offsets[0] + static_cast<int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (e >= offsets[n]) return;
  int64_t lo = 0, hi = n;  // the pair: the last offsets[k] <= e
  while (hi - lo > 1) {
    const int64_t mid = (lo + hi) / 2;
    if (offsets[mid] <= e) lo = mid; else hi = mid;
  }
  const int64_t t = first + lo, local = e - offsets[lo], out = e - offsets[0];
  pair_of[out] = t;
  key[out] = -1;
  const int64_t pl = t % p.planes;
  const int64_t row0 = p.plane_grid[4 * pl], col0 = p.plane_grid[4 * pl + 1];
  if (p.ellipse) {
    const PairEllipse& pe = ellipses[t];
    const int64_t rows = p.plane_grid[4 * pl + 2], cols = p.plane_grid[4 * pl + 3];
    double px, py;
    pair_ellipse_point(pe, local, &px, &py);
    const int64_t in_grid = grid_texel(px, py, p.texel, cols, rows);
    if (in_grid < 0) return;
    const int64_t flat = (row0 + in_grid / cols) * p.width + (col0 + in_grid % cols);
    if (p.texel_mask[flat]) key[out] = t * atlas_texels + flat;
    return;
  }
  if (p.luminaire) {
    LuminairePair g;
    luminaire_setup(p, t, &g);  // kept by setup_pairs_kernel, so it succeeds
    const PhotometricTable table = luminaire_table(p);
    const int64_t ni = g.i1 - g.i0;
    const int64_t i = g.i0 + local % ni, j = g.j0 + local / ni;
    const int64_t flat = (row0 + j) * p.width + (col0 + i);
    if (!p.texel_mask[flat]) return;
    if (sign_changes(luminaire_corner_value(g, table, i, j), luminaire_corner_value(g, table, i + 1, j),
                     luminaire_corner_value(g, table, i, j + 1), luminaire_corner_value(g, table, i + 1, j + 1)))
      key[out] = flat;
    return;
  }
  PairSetup setup;
  int64_t rows, cols;
  pair_setup(p, t, &setup, &rows, &cols);  // kept by setup_pairs_kernel, so it succeeds
  const int64_t ni = setup.i1 - setup.i0;
  const int64_t i = setup.i0 + local % ni, j = setup.j0 + local / ni;
  const int64_t flat = (row0 + j) * p.width + (col0 + i);
  if (!p.texel_mask[flat]) return;
  const PairGeometry& g = setup.g;
  if (sign_changes(corner_value(g, i, j), corner_value(g, i + 1, j), corner_value(g, i, j + 1),
                   corner_value(g, i + 1, j + 1)))
    key[out] = flat;
}

}  // namespace

cudaError_t launch_setup_pairs(const ContourParams& p, int8_t* kept, int64_t* count, void* ellipses,
                               cudaStream_t stream) {
  const int64_t pairs = p.votes * p.planes;
  if (pairs == 0) return cudaSuccess;
  const int threads = 128;
  setup_pairs_kernel<<<static_cast<unsigned>((pairs + threads - 1) / threads), threads, 0, stream>>>(
      p, kept, count, static_cast<PairEllipse*>(ellipses));
  return cudaGetLastError();
}

cudaError_t launch_pair_texels(const ContourParams& p, int64_t first, int64_t n, const int64_t* offsets,
                               int64_t elements, const void* ellipses, int64_t atlas_texels, int64_t* key,
                               int64_t* pair_of, cudaStream_t stream) {
  if (elements == 0 || n == 0) return cudaSuccess;
  const int threads = 256;
  pair_texels_kernel<<<static_cast<unsigned>((elements + threads - 1) / threads), threads, 0, stream>>>(
      p, first, n, offsets, static_cast<const PairEllipse*>(ellipses), atlas_texels, key, pair_of);
  return cudaGetLastError();
}

}  // namespace torchlight
