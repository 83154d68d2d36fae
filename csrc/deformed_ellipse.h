// The paper's deformed ellipse (eqs. 3, 4, 8; §3.3) and its vote table (§5.1.2): math shared by the
// CPU and CUDA kernels. No torch header here (see host_device.h).
//
// Everything is in the normalised frame of one (vote point, plane) pair (docs/how-it-works.md, "Scale invariance"): plane
// coordinates divided by the height h of the vote point above the plane, origin at the foot of the
// perpendicular, y along the receiver's tilt (the in-plane part of its normal), x across it (the
// paper's major axis b1 = n1 x n2). There the normalised irradiance is
//   e(x, y) = max(0, y sin a + cos a) / (1 + x² + y²)²,
// and the contour of a target e_s = ratio * e_max(a) is approximated by eq. 3:
//   (x, y) = (a sin t, y_m + b (cos t + d cos 2t)),  t in [0, 2 pi).
#pragma once

#include <math.h>
#include <stdint.h>

#include "contour_math.h"
#include "host_device.h"

namespace torchlight {

// Line-search samples per fit (the paper's k, Fig. 3) and bisection steps per sample.
constexpr int kEllipseSamples = 20;
constexpr int kBisectionSteps = 60;
constexpr int kFitIterations = 40;

// Vote table grid: alpha in [0, kTableAlphaMax] (uniform), and w = sigma / (1 + sigma) (uniform) with
// sigma = sqrt(ratio^(-1/2) - 1), the radius of the alpha = 0 circle, for ratio in
// [kTableRatioMin, kTableRatioMax]. The w axis spreads the dim end, where the contour grows fastest.
constexpr int kTableAlphas = 61;
constexpr int kTableWs = 61;
constexpr double kTableAlphaMax = 150.0 * M_PI / 180.0;
constexpr double kTableRatioMin = 1e-4;
constexpr double kTableRatioMax = 0.999;

struct DeformedEllipse {
  double a, b, d, y_m;  // eq. 3 with x_m = 0, normalised units
};

// Offset of the brightest point q = (0, v_q) (docs/how-it-works.md, "The brightest point").
C10_HOST_DEVICE inline double brightest_offset(double alpha) {
  return max_normalised_irradiance_offset(cos(alpha), sin(alpha));
}

C10_HOST_DEVICE inline double normalised_irradiance(double x, double y, double cos_a, double sin_a) {
  const double lit = y * sin_a + cos_a;
  const double rho2 = 1.0 + x * x + y * y;
  return lit > 0.0 ? lit / (rho2 * rho2) : 0.0;
}

// Point i of k on the contour e = ratio * e_max(alpha): bisection along the ray from q at angle
// theta_i = 2 pi i / k (direction (sin theta, cos theta)). The contour is star-shaped from q and e
// does not increase along such a ray (docs/how-it-works.md, "Star-shaped contours"), so the crossing is unique.
C10_HOST_DEVICE inline void contour_sample(double alpha, double ratio, int i, int k, double* x, double* y) {
  const double cos_a = cos(alpha), sin_a = sin(alpha);
  const double vq = brightest_offset(alpha);
  const double e_s = ratio * max_normalised_irradiance(cos_a, sin_a);
  const double theta = 2.0 * M_PI * i / k, dx = sin(theta), dy = cos(theta);
  const double bound = pow(e_s, -2.0 / 3.0) - 1.0;  // e <= (1 + x² + y²)^(-3/2) around the foot
  double lo = 0.0, hi = (bound > 0.0 ? sqrt(bound) : 0.0) + fabs(vq);
  for (int it = 0; it < kBisectionSteps; ++it) {
    const double m = 0.5 * (lo + hi);
    if (normalised_irradiance(m * dx, vq + m * dy, cos_a, sin_a) >= e_s) lo = m; else hi = m;
  }
  const double rho = 0.5 * (lo + hi);
  *x = rho * dx;
  *y = vq + rho * dy;
}

// Sampson distance of (x, y) to eq. 4 squared, so one implicit function covers both halves:
//   G = (y - y_mid(x))² / b² + x² / a² - 1,   y_mid = y_m + b d (1 - 2 x² / a²),
// divided by |grad G| (first-order distance to the curve).
C10_HOST_DEVICE inline double ellipse_residual(const double p[4], double x, double y) {
  const double a = p[0], b = p[1], d = p[2], y_m = p[3];
  const double q = x * x / (a * a);
  const double dy = y - (y_m + b * d * (1.0 - 2.0 * q));
  const double g = dy * dy / (b * b) + q - 1.0;
  const double gy = 2.0 * dy / (b * b);
  const double gx = gy * 4.0 * b * d * x / (a * a) + 2.0 * x / (a * a);
  return g / sqrt(gx * gx + gy * gy + 1e-300);
}

C10_HOST_DEVICE inline double ellipse_cost(const double p[4], const double* x, const double* y, int k) {
  double c = 0.0;
  for (int i = 0; i < k; ++i) {
    const double r = ellipse_residual(p, x[i], y[i]);
    c += r * r;
  }
  return c;
}

// Solves the 4x4 system A z = rhs by Gaussian elimination with partial pivoting (A is overwritten).
C10_HOST_DEVICE inline bool solve4(double A[4][4], double rhs[4], double z[4]) {
  for (int c = 0; c < 4; ++c) {
    int piv = c;
    for (int r = c + 1; r < 4; ++r)
      if (fabs(A[r][c]) > fabs(A[piv][c])) piv = r;
    if (!(fabs(A[piv][c]) > 1e-300)) return false;
    if (piv != c) {
      for (int j = 0; j < 4; ++j) { const double t = A[c][j]; A[c][j] = A[piv][j]; A[piv][j] = t; }
      const double t = rhs[c]; rhs[c] = rhs[piv]; rhs[piv] = t;
    }
    for (int r = c + 1; r < 4; ++r) {
      const double f = A[r][c] / A[c][c];
      for (int j = c; j < 4; ++j) A[r][j] -= f * A[c][j];
      rhs[r] -= f * rhs[c];
    }
  }
  for (int c = 3; c >= 0; --c) {
    double s = rhs[c];
    for (int j = c + 1; j < 4; ++j) s -= A[c][j] * z[j];
    z[c] = s / A[c][c];
  }
  return true;
}

// Eq. 8: least-squares fit of (a, b, d, y_m) to k contour samples, Levenberg-Marquardt on the Sampson
// distances (central-difference Jacobian). Started from the samples' extremes: b and the mid line at
// x = 0 from the highest and lowest sample, a and the mid line at x = +-a from the widest one.
C10_HOST_DEVICE inline DeformedEllipse fit_deformed_ellipse(const double* x, const double* y, int k) {
  double ymax = y[0], ymin = y[0], amax = fabs(x[0]), yw = y[0];
  for (int i = 1; i < k; ++i) {
    ymax = y[i] > ymax ? y[i] : ymax;
    ymin = y[i] < ymin ? y[i] : ymin;
    if (fabs(x[i]) > amax) { amax = fabs(x[i]); yw = y[i]; }
  }
  const double b0 = 0.5 * (ymax - ymin), m0 = 0.5 * (ymax + ymin);
  double p[4] = {amax, b0, (m0 - yw) / (2.0 * b0), 0.5 * (m0 + yw)};
  double lambda = 1e-3, cost = ellipse_cost(p, x, y, k);
  for (int it = 0; it < kFitIterations; ++it) {
    double A[4][4] = {{0}}, g[4] = {0};
    for (int i = 0; i < k; ++i) {
      double J[4];
      for (int j = 0; j < 4; ++j) {
        const double h = 1e-6 * (fabs(p[j]) > 1e-3 ? fabs(p[j]) : 1e-3);
        double pp[4] = {p[0], p[1], p[2], p[3]}, pm[4] = {p[0], p[1], p[2], p[3]};
        pp[j] += h;
        pm[j] -= h;
        J[j] = (ellipse_residual(pp, x[i], y[i]) - ellipse_residual(pm, x[i], y[i])) / (2.0 * h);
      }
      const double r = ellipse_residual(p, x[i], y[i]);
      for (int a = 0; a < 4; ++a) {
        g[a] += J[a] * r;
        for (int c = 0; c < 4; ++c) A[a][c] += J[a] * J[c];
      }
    }
    bool accepted = false;
    for (int tries = 0; tries < 8 && !accepted; ++tries) {
      double M[4][4], rhs[4], step[4];
      for (int a = 0; a < 4; ++a) {
        for (int c = 0; c < 4; ++c) M[a][c] = A[a][c] + (a == c ? lambda * A[a][a] : 0.0);
        rhs[a] = -g[a];
      }
      if (solve4(M, rhs, step)) {
        const double q[4] = {p[0] + step[0], p[1] + step[1], p[2] + step[2], p[3] + step[3]};
        if (q[0] > 0.0 && q[1] > 0.0) {
          const double c = ellipse_cost(q, x, y, k);
          if (c < cost) {
            for (int j = 0; j < 4; ++j) p[j] = q[j];
            cost = c;
            accepted = true;
          }
        }
      }
      lambda = accepted ? lambda * 0.3 : lambda * 10.0;
    }
    if (!accepted) break;  // no step lowers the cost any more
  }
  return DeformedEllipse{p[0], p[1], p[2], p[3]};
}

// The paper's direct per-vote fit (§3.3): k line searches from q, then eq. 8.
C10_HOST_DEVICE inline DeformedEllipse fit_contour_ellipse(double alpha, double ratio) {
  double x[kEllipseSamples], y[kEllipseSamples];
  for (int i = 0; i < kEllipseSamples; ++i) contour_sample(alpha, ratio, i, kEllipseSamples, &x[i], &y[i]);
  return fit_deformed_ellipse(x, y, kEllipseSamples);
}

// sigma = sqrt(ratio^(-1/2) - 1) and the table's w = sigma / (1 + sigma).
C10_HOST_DEVICE inline double table_sigma(double ratio) { return sqrt(pow(ratio, -0.5) - 1.0); }
C10_HOST_DEVICE inline double table_w(double ratio) {
  const double s = table_sigma(ratio);
  return s / (1.0 + s);
}

// The table stores smooth functions of (alpha, w): (a / sigma, b / sigma, d, (y_m - v_q) / b).
C10_HOST_DEVICE inline void ellipse_to_table(DeformedEllipse e, double alpha, double ratio, double* out) {
  const double s = table_sigma(ratio);
  out[0] = e.a / s;
  out[1] = e.b / s;
  out[2] = e.d;
  out[3] = (e.y_m - brightest_offset(alpha)) / e.b;
}

C10_HOST_DEVICE inline DeformedEllipse ellipse_from_table(const double* t, double alpha, double ratio) {
  const double s = table_sigma(ratio);
  const double b = t[1] * s;
  return DeformedEllipse{t[0] * s, b, t[2], brightest_offset(alpha) + t[3] * b};
}

// Grid node (i, j) of the table: alpha_i, ratio_j.
C10_HOST_DEVICE inline double table_alpha(int i) { return kTableAlphaMax * i / (kTableAlphas - 1); }
C10_HOST_DEVICE inline double table_ratio(int j) {
  const double w0 = table_w(kTableRatioMax), w1 = table_w(kTableRatioMin);
  const double w = w0 + (w1 - w0) * j / (kTableWs - 1);
  const double s = w / (1.0 - w);
  const double root = 1.0 / (1.0 + s * s);  // ratio^(1/2)
  return root * root;
}

// Fills table[kTableAlphas][kTableWs][4] with fitted ellipses at the grid nodes.
C10_HOST_DEVICE inline void build_table_entry(int i, int j, double* table) {
  const double alpha = table_alpha(i), ratio = table_ratio(j);
  ellipse_to_table(fit_contour_ellipse(alpha, ratio), alpha, ratio, table + 4 * (i * kTableWs + j));
}

C10_HOST_DEVICE inline bool table_covers(double alpha, double ratio) {
  return alpha >= 0.0 && alpha <= kTableAlphaMax && ratio >= kTableRatioMin && ratio <= kTableRatioMax;
}

// Bilinear interpolation in (alpha, w); the caller checks table_covers first.
C10_HOST_DEVICE inline DeformedEllipse lookup_ellipse(const double* table, double alpha, double ratio) {
  const double w0 = table_w(kTableRatioMax), w1 = table_w(kTableRatioMin);
  double fi = alpha / kTableAlphaMax * (kTableAlphas - 1), fj = (table_w(ratio) - w0) / (w1 - w0) * (kTableWs - 1);
  fi = fi < 0.0 ? 0.0 : (fi > kTableAlphas - 1 ? kTableAlphas - 1 : fi);
  fj = fj < 0.0 ? 0.0 : (fj > kTableWs - 1 ? kTableWs - 1 : fj);
  int i = (int)floor(fi), j = (int)floor(fj);
  i = i > kTableAlphas - 2 ? kTableAlphas - 2 : i;
  j = j > kTableWs - 2 ? kTableWs - 2 : j;
  const double ti = fi - i, tj = fj - j;
  double v[4];
  for (int c = 0; c < 4; ++c) {
    const double v00 = table[4 * (i * kTableWs + j) + c], v01 = table[4 * (i * kTableWs + j + 1) + c];
    const double v10 = table[4 * ((i + 1) * kTableWs + j) + c], v11 = table[4 * ((i + 1) * kTableWs + j + 1) + c];
    v[c] = (1 - ti) * ((1 - tj) * v00 + tj * v01) + ti * ((1 - tj) * v10 + tj * v11);
  }
  return ellipse_from_table(v, alpha, ratio);
}

// Parameter steps for drawing the ellipse (eq. 3) with at most `step` between consecutive points:
// |d(x, y)/dt| <= sqrt(a² + b² (1 + 2|d|)²).
C10_HOST_DEVICE inline int64_t ellipse_steps(DeformedEllipse e, double scale, double step) {
  const double b = e.b * (1.0 + 2.0 * fabs(e.d));
  const double speed = scale * sqrt(e.a * e.a + b * b);
  double n = ceil(2.0 * M_PI * speed / step);
  n = n < 16.0 ? 16.0 : (n > 4.0e6 ? 4.0e6 : n);
  return (int64_t)n;
}

C10_HOST_DEVICE inline void ellipse_point(DeformedEllipse e, double t, double* x, double* y) {
  *x = e.a * sin(t);
  *y = e.y_m + e.b * (cos(t) + e.d * cos(2.0 * t));
}

// The deformed ellipse of one culled (vote, plane) pair, ready to draw in plane coordinates (metres).
struct PairEllipse {
  DeformedEllipse e;
  double h, foot_x, foot_y;  // the vote's height over the plane and its foot point
  double tilt_x, tilt_y;     // unit tilt direction in plane coordinates (y of the normalised frame)
  int64_t steps;             // parameter steps, consecutive points at most `reach` metres apart
  double reach;
};

// The pair's ellipse from the vote table (when `table` is not null and covers it) or fitted, with
// steps for points at most `step` metres apart.
C10_HOST_DEVICE inline PairEllipse pair_ellipse(const PairSetup& p, const double* table, double step) {
  const PairGeometry& g = p.g;
  const double tilt = sqrt(g.lit_x * g.lit_x + g.lit_y * g.lit_y);
  const double alpha = atan2(tilt, -dot(g.n_s, g.n_c)), ratio = p.frame.e_s / p.frame.e_max;
  PairEllipse out;
  out.e = table != nullptr && table_covers(alpha, ratio) ? lookup_ellipse(table, alpha, ratio)
                                                         : fit_contour_ellipse(alpha, ratio);
  out.h = p.frame.h;
  out.foot_x = p.frame.foot_x;
  out.foot_y = p.frame.foot_y;
  out.tilt_x = tilt > 1e-12 ? g.lit_x / tilt : 0.0;
  out.tilt_y = tilt > 1e-12 ? g.lit_y / tilt : 1.0;
  out.steps = ellipse_steps(out.e, out.h, step);
  const double b = out.e.b * (1.0 + 2.0 * fabs(out.e.d));
  out.reach = 2.0 * M_PI * out.h * sqrt(out.e.a * out.e.a + b * b) / (double)out.steps;
  return out;
}

// Point k of the pair's ellipse in plane coordinates (metres); x runs across the tilt (the paper's
// major axis b1 = n1 x n2, up to sign).
C10_HOST_DEVICE inline void pair_ellipse_point(const PairEllipse& p, int64_t k, double* px, double* py) {
  double x, y;
  ellipse_point(p.e, 2.0 * M_PI * (double)k / (double)p.steps, &x, &y);
  *px = p.foot_x + p.h * (x * p.tilt_y + y * p.tilt_x);
  *py = p.foot_y + p.h * (-x * p.tilt_x + y * p.tilt_y);
}

// The texel (j * cols + i) of a plane grid under a plane point, or -1 off the grid.
C10_HOST_DEVICE inline int64_t grid_texel(double px, double py, double texel, int64_t cols, int64_t rows) {
  const double fi = floor(px / texel), fj = floor(py / texel);
  if (fi < 0.0 || fj < 0.0 || fi >= (double)cols || fj >= (double)rows) return -1;
  return (int64_t)fj * cols + (int64_t)fi;
}

}  // namespace torchlight
