// Iso-irradiance contours of a standard light: the math shared by the CPU and CUDA vote kernels.
//
// A standard light of power `power` at c on plane P (normal n_c) gives a receiver s (normal n_s)
//   E(s, c) = power * max(0, <n_c, s - c>) * max(0, <n_s, c - s>) / (pi |c - s|^4)    (paper eq. 2).
// Vote point s with target E_s votes for every texel of P that the iso-line E(s, .) = E_s crosses,
// i.e. whose four corners do not all lie on the same side of it (docs/how-it-works.md, "Exact contours on the raster"). Double precision,
// so the CPU kernel, the CUDA kernel and the float64 reference mark the same texels.
// No torch header here (see host_device.h).
#pragma once

#include <math.h>
#include <stdint.h>

#include "host_device.h"

namespace torchlight {

struct Vec3 {
  double x, y, z;
};

C10_HOST_DEVICE inline Vec3 make_vec3(const float* p) { return Vec3{p[0], p[1], p[2]}; }
C10_HOST_DEVICE inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
C10_HOST_DEVICE inline Vec3 sub(Vec3 a, Vec3 b) { return Vec3{a.x - b.x, a.y - b.y, a.z - b.z}; }
C10_HOST_DEVICE inline Vec3 axpy(double a, Vec3 x, Vec3 y) { return Vec3{a * x.x + y.x, a * x.y + y.y, a * x.z + y.z}; }

// Point-form irradiance at s (normal n_s) from a light at c (normal n_c), per unit power.
C10_HOST_DEVICE inline double point_irradiance(Vec3 s, Vec3 n_s, Vec3 c, Vec3 n_c) {
  const Vec3 d = sub(c, s);  // receiver -> emitter
  const double r2 = dot(d, d);
  if (r2 <= 1e-24) return 0.0;
  const double cos_s = dot(n_s, d), cos_c = -dot(n_c, d);
  if (cos_s <= 0.0 || cos_c <= 0.0) return 0.0;
  return cos_s * cos_c / (M_PI * r2 * r2);
}

// Offset v_q (in units of h, along the receiver's tilt) of the brightest point on the plane.
C10_HOST_DEVICE inline double max_normalised_irradiance_offset(double cos_alpha, double sin_alpha) {
  const double denominator = 2.0 * cos_alpha + sqrt(4.0 * cos_alpha * cos_alpha + 3.0 * sin_alpha * sin_alpha);
  return denominator > 0.0 ? sin_alpha / denominator : 0.0;
}

// Brightest normalised irradiance e = E·pi·h²/power that a light on a plane can give a receiver at
// angle alpha between the normals (cos_alpha = <n_s, n_c>, up to sign): on the symmetry axis at
// v_q = sin a / (2 cos a + sqrt(4 cos² a + 3 sin² a)) (docs/how-it-works.md, "The brightest point").
C10_HOST_DEVICE inline double max_normalised_irradiance(double cos_alpha, double sin_alpha) {
  const double denominator = 2.0 * cos_alpha + sqrt(4.0 * cos_alpha * cos_alpha + 3.0 * sin_alpha * sin_alpha);
  if (!(denominator > 0.0)) return 0.0;  // receiver faces straight away from the plane
  const double vq = sin_alpha / denominator;
  const double rho2 = 1.0 + vq * vq;
  const double lit = vq * sin_alpha + cos_alpha;
  return lit > 0.0 ? lit / (rho2 * rho2) : 0.0;
}

// The geometry of one (vote point, plane) pair in the plane's coordinates.
struct PairFrame {
  double h;       // height of s above the plane (> 0 when s is in front), metres
  double foot_x;  // foot of the perpendicular from s, along u, metres from the plane origin
  double foot_y;  // ... along v
  double e_s;     // normalised target e_s = E_s·pi·h²/power
  double e_max;   // brightest e on the (infinite) plane
};

C10_HOST_DEVICE inline PairFrame pair_frame(Vec3 s, Vec3 n_s, double e_target, double power, Vec3 origin, Vec3 u,
                                            Vec3 v, Vec3 n_c) {
  PairFrame f;
  const Vec3 rel = sub(s, origin);
  f.h = dot(rel, n_c);
  f.foot_x = dot(rel, u);
  f.foot_y = dot(rel, v);
  f.e_s = e_target * M_PI * f.h * f.h / power;
  // alpha: angle between n_s and -n_c (the receiver faces the light when they are opposite);
  // sin alpha is the tilt of n_s within the plane.
  const double cos_a = -dot(n_s, n_c);
  const double in_plane_x = dot(n_s, u), in_plane_y = dot(n_s, v);
  const double sin_a = sqrt(in_plane_x * in_plane_x + in_plane_y * in_plane_y);
  f.e_max = max_normalised_irradiance(cos_a, sin_a);
  return f;
}

// Whether the contour of this pair can be non-empty: s in front of the plane and E_s reachable.
C10_HOST_DEVICE inline bool contour_possible(const PairFrame& f) { return f.h > 0.0 && f.e_s > 0.0 && f.e_s < f.e_max; }

// Radius (metres, around the foot point) outside which E < E_s for sure: with (u, v) scaled by h,
// e <= (1 + u² + v²)^(-3/2), so u² + v² <= e_s^(-2/3) - 1 on and inside the contour.
C10_HOST_DEVICE inline double contour_radius_bound(const PairFrame& f) {
  const double rho2 = pow(f.e_s, -2.0 / 3.0) - 1.0;
  return rho2 > 0.0 ? f.h * sqrt(rho2) : 0.0;
}

// Corner index range [lo, hi] (inclusive) of a texel grid with `count` texels along one axis that
// the interval [centre - radius, centre + radius] (metres) touches, one texel of margin.
C10_HOST_DEVICE inline void corner_range(double centre, double radius, double texel, int64_t count, int64_t* lo,
                                         int64_t* hi) {
  double a = floor((centre - radius) / texel) - 1.0, b = ceil((centre + radius) / texel) + 1.0;
  a = a < 0.0 ? 0.0 : a;
  b = b > (double)count ? (double)count : b;
  *lo = (int64_t)a;
  *hi = (int64_t)b;
}

// Signed contour function at a plane point (x, y) metres: E(s, c) - E_s (per the pair's power).
C10_HOST_DEVICE inline double contour_value(Vec3 s, Vec3 n_s, double e_target, double power, Vec3 origin, Vec3 u,
                                            Vec3 v, Vec3 n_c, double x, double y) {
  const Vec3 c = axpy(y, v, axpy(x, u, origin));
  return power * point_irradiance(s, n_s, c, n_c) - e_target;
}

// Whether a plane rectangle (corner `origin`, edges ex·u and ey·v) has any point strictly in front of
// the receiver's tangent plane; if not, cos_s <= 0 on all of it and it gets no votes.
C10_HOST_DEVICE inline bool rectangle_in_front(Vec3 s, Vec3 n_s, Vec3 origin, Vec3 u, Vec3 v, double ex, double ey) {
  const double base = dot(n_s, sub(origin, s)), du = ex * dot(n_s, u), dv = ey * dot(n_s, v);
  const double best = base + (du > 0.0 ? du : 0.0) + (dv > 0.0 ? dv : 0.0);
  return best > 0.0;
}

// A texel is on the contour iff its corners are not all on one side (>= 0 vs < 0).
C10_HOST_DEVICE inline bool sign_changes(double a, double b, double c, double d) {
  const int inside = (a >= 0.0) + (b >= 0.0) + (c >= 0.0) + (d >= 0.0);
  return inside > 0 && inside < 4;
}

// Inputs of one (vote, plane) pair that survived culling: what the rasterizers need.
struct PairGeometry {
  Vec3 s, n_s, origin, u, v, n_c;
  double e_target, power, texel;
  double foot_x, foot_y, radius;  // radius bound around the foot point, metres
  double lit0, lit_x, lit_y;      // cos_s > 0  <=>  lit0 + x·lit_x + y·lit_y > 0 (plane coordinates)
};

// One (vote, plane) pair after culling: its frame, its geometry, and its corner box [i0, i1] x [j0, j1].
struct PairSetup {
  PairFrame frame;
  PairGeometry g;
  int64_t i0, i1, j0, j1;
};

// Culls a pair and sets it up: false when the vote is behind the plane (lights emit to their front),
// the plane behind the vote's tangent plane, the contour empty by the closed-form maximum, or its
// radius bound misses the plane's grid (rows x cols texels). The CPU and CUDA kernels share this.
C10_HOST_DEVICE inline bool setup_pair(Vec3 s, Vec3 n_s, double e_target, double power, double texel, Vec3 origin,
                                       Vec3 u, Vec3 v, Vec3 n_c, int64_t rows, int64_t cols, PairSetup* out) {
  const PairFrame pf = pair_frame(s, n_s, e_target, power, origin, u, v, n_c);
  if (!contour_possible(pf)) return false;
  if (!rectangle_in_front(s, n_s, origin, u, v, cols * texel, rows * texel)) return false;
  const double radius = contour_radius_bound(pf);
  corner_range(pf.foot_x, radius, texel, cols, &out->i0, &out->i1);
  corner_range(pf.foot_y, radius, texel, rows, &out->j0, &out->j1);
  if (out->i1 <= out->i0 || out->j1 <= out->j0) return false;
  out->frame = pf;
  out->g = PairGeometry{s, n_s, origin, u, v, n_c, e_target, power, texel, pf.foot_x, pf.foot_y, radius,
                        dot(n_s, sub(origin, s)), dot(n_s, u), dot(n_s, v)};
  return true;
}

// Contour value at corner (i, j) of the plane's grid; corners outside the radius bound or behind the
// receiver are outside the contour for certain, so eq. 2 is not evaluated there.
C10_HOST_DEVICE inline double corner_value(const PairGeometry& g, int64_t i, int64_t j) {
  const double x = i * g.texel, y = j * g.texel, dx = x - g.foot_x, dy = y - g.foot_y;
  if (dx * dx + dy * dy > g.radius * g.radius || g.lit0 + x * g.lit_x + y * g.lit_y <= 0.0) return -1.0;
  return contour_value(g.s, g.n_s, g.e_target, g.power, g.origin, g.u, g.v, g.n_c, x, y);
}

}  // namespace torchlight
