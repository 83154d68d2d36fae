// Launchers of the contour_candidates CUDA kernels; plain C++ so torch glue and nvcc-only builds share it.
#pragma once

#include <cuda_runtime.h>
#include <stdint.h>

namespace torchlight {

// Inputs of one contour_candidates call, all device pointers (layouts as in csrc/torchlight.cpp).
struct ContourParams {
  const float* vote_pos;        // [S, 3]
  const float* vote_normal;     // [S, 3]
  const float* vote_irradiance; // [S]
  const int64_t* vote_plane;    // [S]
  const float* plane_frame;     // [P, 4, 3]
  const int64_t* plane_grid;    // [P, 4]
  const bool* plane_allowed;    // [P]
  const bool* texel_mask;       // [H, W]
  int64_t votes, planes, width; // S, P, W
  double texel, power;
  bool ellipse;                 // draw the deformed ellipse (else the exact iso-line)
  const double* table;          // vote table for ellipses (null: fit every pair)
  // A photometric luminaire instead of the standard Lambertian light (csrc/luminaire_math.h): its type C
  // table per lumen, device pointers (c [nc], gamma [ng] degrees; value [nc, ng] cd/lm), exact mode only.
  bool luminaire = false;
  const double* lum_c = nullptr;
  const double* lum_gamma = nullptr;
  const double* lum_value = nullptr;
  int64_t lum_nc = 0, lum_ng = 0;
  double lum_peak = 0.0;
};

// Bytes of one pair's drawing state for ellipses (a PairEllipse).
size_t pair_ellipse_bytes();

// Per pair t = vote * P + plane: kept[t] = 1 if it survives culling, count[t] = its texels to test
// (exact: its corner box's texels; ellipse: its parameter steps), and for ellipses its drawing state
// in `ellipses` (pair_ellipse_bytes() each; may be null otherwise).
cudaError_t launch_setup_pairs(const ContourParams& p, int8_t* kept, int64_t* count, void* ellipses,
                               cudaStream_t stream);

// The `elements` = offsets[n] - offsets[0] elements of pairs first .. first + n - 1 (offsets, device:
// their n + 1 running totals of counts). Element e (0-based in this range) of pair t: pair_of[e] = t,
// and in exact mode key[e] = the atlas texel (row * W + col) if it straddles the contour and is
// covered, else -1; in ellipse mode key[e] = t * atlas_texels + the covered atlas texel under the
// ellipse's point, else -1.
cudaError_t launch_pair_texels(const ContourParams& p, int64_t first, int64_t n, const int64_t* offsets,
                               int64_t elements, const void* ellipses, int64_t atlas_texels, int64_t* key,
                               int64_t* pair_of, cudaStream_t stream);

}  // namespace torchlight
