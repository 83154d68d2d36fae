// Iso-illuminance contours of a manufacturer's luminaire: the math the CPU (and CUDA) vote kernels share.
//
// A luminaire of flux `power` at c on plane P (its axis n_c: gamma = 0; C = 0 along the plane's u,
// C = 90 along u x n_c = -v: counterclockwise seen from behind the luminaire, as IES files and Radiance's
// ies2rad have it) gives a receiver s (normal n_s), d = s - c, r = |d|,
//   E(s, c) = power * I1(C, gamma) * max(0, <n_s, -d>) / r^3,   gamma = acos(<d, n_c> / r),
//   C = atan2(-<d, v>, <d, u>),
// with I1 the intensity per lumen (cd/lm) on a type C table, bilinear as the file readers interpolate,
// and no light behind the plane (<d, n_c> <= 0). Vote point s with target E_s votes for the texels of P
// whose corners straddle E(s, .) = E_s. No closed form bounds E's level sets (a batwing's are not
// convex), so the kernels test every corner within the reach r <= sqrt(power * I1_max / E_s), or, with
// the table's envelope (the largest intensity at gamma or beyond), within the smallest radius rho on the
// plane beyond which power * envelope(gamma(rho)) / (h^2 + rho^2) < E_s: a downlight's light falls off
// with gamma as well as with distance, and its reach is a fraction of the first (the same corners
// straddle the contour: outside either reach E < E_s).
// Double precision; no torch header here (see host_device.h).
#pragma once

#include <math.h>
#include <stdint.h>

#include "contour_math.h"
#include "host_device.h"

namespace torchlight {

// A type C intensity table per lumen: angles in degrees (c over 0..360, gamma over 0..180, increasing)
// and values[i * ng + j] at (c[i], gamma[j]), cd/lm; peak = the largest value.
struct PhotometricTable {
  const double* c;
  const double* gamma;
  const double* value;
  int64_t nc, ng;
  double peak;
  bool symmetric = false;  // every C row the same (rotational symmetry): the lookup needs no C
  // envelope[j]: the largest value at any C and any gamma[j'], j' >= j (an intensity between gamma[j] and
  // gamma[j + 1] is at most envelope[j]); null: the peak bounds every angle. Only for a table whose
  // angles span gamma 0..90 (a plane's points lie in front of it: no lookup outside the table).
  const double* envelope = nullptr;
};

// The largest i in [0, n - 2] with x[i] <= v (x increasing), by bisection.
C10_HOST_DEVICE inline int64_t bracket(const double* x, int64_t n, double v) {
  int64_t lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const int64_t mid = (lo + hi) / 2;
    if (x[mid] <= v) lo = mid; else hi = mid;
  }
  return lo;
}

C10_HOST_DEVICE inline double table_intensity(const PhotometricTable& t, double c_deg, double gamma_deg) {
  const int64_t j = bracket(t.gamma, t.ng, gamma_deg);
  const double tg = (gamma_deg - t.gamma[j]) / (t.gamma[j + 1] - t.gamma[j]);
  if (t.symmetric) return t.value[j] * (1.0 - tg) + t.value[j + 1] * tg;
  const int64_t i = bracket(t.c, t.nc, c_deg);
  const double tc = (c_deg - t.c[i]) / (t.c[i + 1] - t.c[i]);
  const double* a = t.value + i * t.ng;
  const double* b = t.value + (i + 1) * t.ng;
  const double low = a[j] * (1.0 - tg) + a[j + 1] * tg, high = b[j] * (1.0 - tg) + b[j + 1] * tg;
  return low * (1.0 - tc) + high * tc;
}

// Illuminance at s (normal n_s) from a luminaire of flux `power` at c (axis n_c, C = 0 along u, 90 along -v).
C10_HOST_DEVICE inline double luminaire_illuminance(Vec3 s, Vec3 n_s, Vec3 c, Vec3 n_c, Vec3 u, Vec3 v, double power,
                                                    const PhotometricTable& t) {
  const Vec3 d = sub(s, c);
  const double r2 = dot(d, d);
  if (r2 <= 1e-24) return 0.0;
  const double r = sqrt(r2), front = dot(d, n_c), cos_s = -dot(n_s, d) / r;
  if (front <= 0.0 || cos_s <= 0.0) return 0.0;
  double cg = front / r;
  cg = cg > 1.0 ? 1.0 : cg;
  const double gamma = acos(cg) * (180.0 / M_PI);
  double cdeg = 0.0;
  if (!t.symmetric) {
    cdeg = atan2(-dot(d, v), dot(d, u)) * (180.0 / M_PI);
    cdeg = cdeg < 0.0 ? cdeg + 360.0 : cdeg;
  }
  return power * table_intensity(t, cdeg, gamma) * cos_s / r2;
}

// Geometry of one (vote, plane) pair that survived culling: the corner box to test, [i0, i1] x [j0, j1].
struct LuminairePair {
  Vec3 s, n_s, origin, u, v, n_c;
  double e_target, power, texel, foot_x, foot_y, radius;
  int64_t i0, i1, j0, j1;
};

// Culls a pair: false when the vote is behind the plane, the plane behind the vote's tangent plane, E_s
// above what the luminaire can give at the vote's height (power * peak / h^2), or the reach misses the
// plane's grid (rows x cols texels).
C10_HOST_DEVICE inline bool setup_luminaire_pair(Vec3 s, Vec3 n_s, double e_target, double power, double texel,
                                                 const PhotometricTable& t, Vec3 origin, Vec3 u, Vec3 v, Vec3 n_c,
                                                 int64_t rows, int64_t cols, LuminairePair* out) {
  const Vec3 rel = sub(s, origin);
  const double h = dot(rel, n_c);
  if (!(h > 0.0) || !(e_target > 0.0) || !(t.peak > 0.0)) return false;
  const double reach2 = power * t.peak / e_target;  // r^2 <= power * I1 / E_s on and inside the contour
  if (reach2 <= h * h) return false;
  if (!rectangle_in_front(s, n_s, origin, u, v, cols * texel, rows * texel)) return false;
  out->radius = sqrt(reach2 - h * h);
  if (t.envelope != nullptr) {  // the envelope's reach: bisect the bound, which falls as rho grows
    double lo = 0.0, hi = out->radius;
    for (int step = 0; step < 40 && hi - lo > 1e-4 * texel; ++step) {
      const double mid = 0.5 * (lo + hi), r2 = h * h + mid * mid;
      const double gamma = acos(fmin(1.0, h / sqrt(r2))) * (180.0 / M_PI);
      if (power * t.envelope[bracket(t.gamma, t.ng, gamma)] / r2 < e_target) hi = mid; else lo = mid;
    }
    out->radius = fmin(out->radius, hi * (1.0 + 1e-6) + 1e-9);  // a hair more: rounding never drops a corner
  }
  out->foot_x = dot(rel, u);
  out->foot_y = dot(rel, v);
  corner_range(out->foot_x, out->radius, texel, cols, &out->i0, &out->i1);
  corner_range(out->foot_y, out->radius, texel, rows, &out->j0, &out->j1);
  if (out->i1 <= out->i0 || out->j1 <= out->j0) return false;
  out->s = s; out->n_s = n_s; out->origin = origin; out->u = u; out->v = v; out->n_c = n_c;
  out->e_target = e_target; out->power = power; out->texel = texel;
  return true;
}

// E - E_s at corner (i, j) of the plane's grid; outside the reach it is negative for certain.
C10_HOST_DEVICE inline double luminaire_corner_value(const LuminairePair& g, const PhotometricTable& t, int64_t i,
                                                     int64_t j) {
  const double x = i * g.texel, y = j * g.texel, dx = x - g.foot_x, dy = y - g.foot_y;
  if (dx * dx + dy * dy > g.radius * g.radius) return -1.0;
  const Vec3 c = axpy(y, g.v, axpy(x, g.u, g.origin));
  return luminaire_illuminance(g.s, g.n_s, c, g.n_c, g.u, g.v, g.power, t) - g.e_target;
}

}  // namespace torchlight
