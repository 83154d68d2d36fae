// Area of a triangle inside one atlas texel: the math shared by the CPU and CUDA kernels.
//
// Coordinates are in texel units of the atlas: x is the column, y the row, and texel (row, col)
// is the unit square [col, col + 1] x [row, row + 1]. No torch header here (see host_device.h).
#pragma once

#include <stdint.h>

#include "host_device.h"

namespace torchlight {

// Inputs of the texel-coverage kernels; every pointer is contiguous device (or host) memory.
struct TexelCoverageParams {
  const float* tri_xy;               // [T, 3, 2] triangle corners, atlas texel units (x = col, y = row)
  const int64_t* plane_tri_offsets;  // [P + 1] triangles of plane p are [offsets[p], offsets[p + 1])
  const int64_t* texel_plane;        // [H, W] plane that owns each texel, -1 for gutters
  float* coverage;                   // [H, W] output: covered fraction of each texel, in [0, 1]
  int64_t num_planes;                // P
  int64_t height;                    // H
  int64_t width;                     // W
};

// Signed area of a polygon with n vertices (shoelace formula).
C10_HOST_DEVICE inline float polygon_area(const float* xs, const float* ys, int n) {
  float twice = 0.f;
  for (int k = 0; k < n; ++k) {
    const int l = (k + 1 == n) ? 0 : k + 1;
    twice += xs[k] * ys[l] - xs[l] * ys[k];
  }
  return 0.5f * twice;
}

// Keeps the part of polygon (xs, ys, n) where sign * (coord - bound) <= 0, coord being x (axis 0)
// or y (axis 1). One Sutherland-Hodgman step; a convex polygon gains at most one vertex.
C10_HOST_DEVICE inline int clip_half_plane(const float* xs, const float* ys, int n, int axis, float bound,
                                           float sign, float* out_x, float* out_y) {
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const int l = (k + 1 == n) ? 0 : k + 1;
    const float dk = sign * ((axis == 0 ? xs[k] : ys[k]) - bound);
    const float dl = sign * ((axis == 0 ? xs[l] : ys[l]) - bound);
    if (dk <= 0.f) {
      out_x[m] = xs[k];
      out_y[m] = ys[k];
      ++m;
    }
    if ((dk < 0.f && dl > 0.f) || (dk > 0.f && dl < 0.f)) {
      const float t = dk / (dk - dl);
      out_x[m] = xs[k] + t * (xs[l] - xs[k]);
      out_y[m] = ys[k] + t * (ys[l] - ys[k]);
      ++m;
    }
  }
  return m;
}

// Area of triangle `tri` ([3][2], x then y) inside the unit square with lower corner (x0, y0).
C10_HOST_DEVICE inline float triangle_texel_area(const float* tri, float x0, float y0) {
  // A triangle clipped by four half-planes has at most 7 vertices; 8 leaves room.
  float ax[8], ay[8], bx[8], by[8];
  // Work relative to the texel corner so float32 keeps its precision far from the atlas origin.
  for (int k = 0; k < 3; ++k) {
    ax[k] = tri[2 * k] - x0;
    ay[k] = tri[2 * k + 1] - y0;
  }
  int n = 3;
  n = clip_half_plane(ax, ay, n, 0, 0.f, -1.f, bx, by);  // x >= 0
  n = clip_half_plane(bx, by, n, 0, 1.f, 1.f, ax, ay);   // x <= 1
  n = clip_half_plane(ax, ay, n, 1, 0.f, -1.f, bx, by);  // y >= 0
  n = clip_half_plane(bx, by, n, 1, 1.f, 1.f, ax, ay);   // y <= 1
  if (n < 3) return 0.f;
  const float area = polygon_area(ax, ay, n);
  return area < 0.f ? -area : area;
}

// Covered fraction of texel (row, col) by the triangles [first, last) of its plane, summed in
// triangle order: the one sum both kernels call, so both give the same floats.
C10_HOST_DEVICE inline float texel_coverage_at(const float* tri_xy, int64_t first, int64_t last, int64_t row,
                                               int64_t col) {
  float sum = 0.f;
  const float x0 = static_cast<float>(col), y0 = static_cast<float>(row);
  for (int64_t t = first; t < last; ++t) {
    const float* c = tri_xy + 6 * t;
    // A triangle whose bounding box misses the texel adds nothing: skip the clipping (adding 0 would
    // leave the sum as it is, so the result does not depend on this test).
    const float xmin = fminf(c[0], fminf(c[2], c[4])), xmax = fmaxf(c[0], fmaxf(c[2], c[4]));
    const float ymin = fminf(c[1], fminf(c[3], c[5])), ymax = fmaxf(c[1], fmaxf(c[3], c[5]));
    if (xmax <= x0 || xmin >= x0 + 1.f || ymax <= y0 || ymin >= y0 + 1.f) continue;
    sum += triangle_texel_area(c, x0, y0);
  }
  return sum > 1.f ? 1.f : sum;
}

}  // namespace torchlight
