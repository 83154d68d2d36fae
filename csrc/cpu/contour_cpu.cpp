// CPU kernel of torchlight::contour_candidates: (vote, texel) pairs on exact iso-irradiance contours.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "contour_math.h"
#include "cpu/candidates.h"
#include "cpu/ellipse_table.h"
#include "deformed_ellipse.h"

namespace torchlight {

namespace {

// Bounding boxes with more corners than this are rasterized by the row march, smaller ones densely.
constexpr int64_t kDenseCorners = 400;

void check_float(const at::Tensor& t, const char* name, std::initializer_list<int64_t> shape) {
  TORCH_CHECK(t.scalar_type() == at::kFloat, "contour_candidates: ", name, " must be float32, got ", t.scalar_type());
  TORCH_CHECK(t.dim() == (int64_t)shape.size(), "contour_candidates: ", name, " has ", t.dim(), " dims, expected ",
              shape.size());
  int64_t k = 0;
  for (int64_t n : shape) {
    TORCH_CHECK(n < 0 || t.size(k) == n, "contour_candidates: ", name, " has shape ", t.sizes(), ", dim ", k,
                " must be ", n);
    ++k;
  }
}


// Largest contour value on corner row j between columns lo and hi (metres lo·t .. hi·t), by golden
// section on the lit part of the row. E is quasi-concave there (every level set {E >= E_s} is convex),
// so the search is sound. Returns the column (corner index, possibly fractional) of the maximum.
inline double row_argmax(const PairGeometry& g, int64_t j, int64_t lo, int64_t hi, double* best) {
  const double y = j * g.texel;
  double a = lo * g.texel, b = hi * g.texel;
  if (g.lit_x != 0.0) {  // keep the lit half-line only
    const double edge = -(g.lit0 + y * g.lit_y) / g.lit_x;
    if (g.lit_x > 0.0) a = std::max(a, edge); else b = std::min(b, edge);
  } else if (g.lit0 + y * g.lit_y <= 0.0) {
    *best = -1.0;
    return lo;
  }
  if (a > b) {
    *best = -1.0;
    return lo;
  }
  const double r = 0.6180339887498949;
  double c = b - r * (b - a), d = a + r * (b - a);
  auto f = [&](double x) { return contour_value(g.s, g.n_s, g.e_target, g.power, g.origin, g.u, g.v, g.n_c, x, y); };
  double fc = f(c), fd = f(d);
  for (int it = 0; it < 60 && b - a > 1e-9 * g.texel; ++it) {
    if (fc > fd) { b = d; d = c; fd = fc; c = b - r * (b - a); fc = f(c); }
    else { a = c; c = d; fc = fd; d = a + r * (b - a); fd = f(d); }
  }
  const double x = 0.5 * (a + b);
  *best = f(x);
  return x / g.texel;
}

// The inside corners [*a, *b] of row j (an interval: the region is convex), found by marching from the
// neighbouring row's interval [hint_a, hint_b]; with no usable hint, from the row's maximum.
// Returns false when the row has no inside corner; *continues says whether the continuous region
// still meets this row (so rows beyond it may have inside corners).
inline bool row_interval(const PairGeometry& g, int64_t j, int64_t i0, int64_t i1, int64_t hint_a, int64_t hint_b,
                         int64_t* a, int64_t* b, bool* continues) {
  auto in = [&](int64_t i) { return corner_value(g, i, j) >= 0.0; };
  int64_t k = -1;
  if (hint_a <= hint_b) {
    for (int64_t i = std::max(hint_a, i0); i <= std::min(hint_b, i1); ++i) {
      if (in(i)) { k = i; break; }
    }
  }
  *continues = true;
  if (k < 0) {
    double best;
    const double x = row_argmax(g, j, i0, i1, &best);
    if (best < 0.0) {
      *continues = false;
      return false;
    }
    const int64_t f = std::max(i0, std::min(i1, (int64_t)std::floor(x))), c = std::min(i1, f + 1);
    if (in(f)) k = f; else if (in(c)) k = c;
    if (k < 0) return false;  // the region crosses this row between two corners
  }
  int64_t lo = k, hi = k;
  while (lo - 1 >= i0 && in(lo - 1)) --lo;
  int64_t start = (hint_a <= hint_b) ? std::min(std::max(hint_b, k), i1) : k;
  if (start > k && in(start)) {
    hi = start;
    while (hi + 1 <= i1 && in(hi + 1)) ++hi;
  } else {
    // the right end lies between k and start
    int64_t m = start;
    while (m > k && !in(m)) --m;
    hi = m;
    while (hi + 1 <= i1 && in(hi + 1)) ++hi;
  }
  *a = lo;
  *b = hi;
  return true;
}


// Row march over one pair: the inside interval of every corner row in [j0, j1], rows visited outward
// from row js, each found from its neighbour's interval. Cost grows with the contour's length, not
// its area. Empty intervals have a > b. Returns false if no row from js finds the region (the caller
// then scans densely).
inline bool march_rows(const PairGeometry& g, int64_t i0, int64_t i1, int64_t j0, int64_t j1, int64_t js,
                       std::vector<int64_t>& a, std::vector<int64_t>& b) {
  const int64_t rows = j1 - j0 + 1;
  a.assign(rows, 1);
  b.assign(rows, 0);
  bool cont;
  if (!row_interval(g, js, i0, i1, 1, 0, &a[js - j0], &b[js - j0], &cont)) return false;
  for (int step : {-1, 1}) {
    int64_t ha = a[js - j0], hb = b[js - j0];
    for (int64_t j = js + step; j >= j0 && j <= j1; j += step) {
      int64_t ra, rb;
      if (row_interval(g, j, i0, i1, ha, hb, &ra, &rb, &cont)) {
        a[j - j0] = ra;
        b[j - j0] = rb;
        ha = ra;
        hb = rb;
      } else if (!cont) {
        break;  // the convex region has ended in this direction
      }  // else: the region passes between corners here; keep the last interval as the hint
    }
  }
  return true;
}

// Texels of texel row j (between corner rows j and j + 1) whose corners straddle the contour, given
// both rows' inside intervals, in increasing column order. Only texels next to an interval end, or
// over corners whose inside-ness differs between the rows, can qualify.
template <typename Emit>
inline void emit_row(int64_t j, int64_t a0, int64_t b0, int64_t a1, int64_t b1, int64_t i0, int64_t i1,
                     std::vector<int64_t>& cand, Emit emit) {
  cand.clear();
  const bool e0 = a0 <= b0, e1 = a1 <= b1;
  if (!e0 && !e1) return;
  auto add_corner = [&](int64_t k) { cand.push_back(k - 1); cand.push_back(k); };  // both texels at corner k
  const bool overlap = e0 && e1 && a0 <= b1 && a1 <= b0;
  if (overlap) {
    for (int64_t k = std::min(a0, a1); k <= std::max(a0, a1); ++k) add_corner(k);
    for (int64_t k = std::min(b0, b1); k <= std::max(b0, b1); ++k) add_corner(k);
  } else {
    if (e0) for (int64_t k = a0; k <= b0; ++k) add_corner(k);
    if (e1) for (int64_t k = a1; k <= b1; ++k) add_corner(k);
  }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  auto in0 = [&](int64_t k) { return e0 && a0 <= k && k <= b0; };
  auto in1 = [&](int64_t k) { return e1 && a1 <= k && k <= b1; };
  for (int64_t i : cand) {
    if (i < i0 || i >= i1) continue;
    const int inside = in0(i) + in0(i + 1) + in1(i) + in1(i + 1);
    if (inside > 0 && inside < 4) emit(i, j);
  }
}

// Texels of a plane grid (cols x rows) that the pair's deformed ellipse passes through, drawn
// parametrically (eq. 3), as flat in-grid indices j * cols + i, sorted and unique. Off the grid the
// parameter jumps ahead by the distance to the grid over the most a step can move, so a contour far
// larger than its plane costs little; every in-grid point is still visited (the CUDA kernel visits all).
inline void ellipse_texels(const PairEllipse& pe, double texel, int64_t cols, int64_t rows, std::vector<int64_t>& out) {
  out.clear();
  const double width = cols * texel, height = rows * texel;
  int64_t last = -1;
  for (int64_t k = 0; k < pe.steps;) {
    double px, py;
    pair_ellipse_point(pe, k, &px, &py);
    const int64_t flat = grid_texel(px, py, texel, cols, rows);
    if (flat < 0) {
      // Consecutive points are at most `reach` apart, so the next floor(off / reach) - 1 are off the grid too.
      const double ox = px < 0.0 ? -px : (px > width ? px - width : 0.0);
      const double oy = py < 0.0 ? -py : (py > height ? py - height : 0.0);
      const double skip = std::floor((ox > oy ? ox : oy) / pe.reach);
      k += skip > 1.0 ? (int64_t)std::min(skip, (double)pe.steps) : 1;
      continue;
    }
    if (flat != last) out.push_back(flat);
    last = flat;
    ++k;
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace

void check_contour_inputs(const at::Tensor& vote_pos, const at::Tensor& vote_normal, const at::Tensor& vote_irradiance,
                          const at::Tensor& vote_plane, const at::Tensor& plane_frame, const at::Tensor& plane_grid,
                          const at::Tensor& plane_allowed, const at::Tensor& texel_mask, double texel, double power,
                          const std::string& contour, c10::DeviceType device) {
  const int64_t S = vote_pos.size(0), P = plane_frame.size(0);
  check_float(vote_pos, "vote_pos", {-1, 3});
  check_float(vote_normal, "vote_normal", {S, 3});
  check_float(vote_irradiance, "vote_irradiance", {S});
  check_float(plane_frame, "plane_frame", {-1, 4, 3});
  TORCH_CHECK(vote_plane.scalar_type() == at::kLong && vote_plane.dim() == 1 && vote_plane.size(0) == S,
              "contour_candidates: vote_plane must be int64 [S]");
  TORCH_CHECK(plane_grid.scalar_type() == at::kLong && plane_grid.dim() == 2 && plane_grid.size(0) == P &&
                  plane_grid.size(1) == 4,
              "contour_candidates: plane_grid must be int64 [P, 4] (row0, col0, rows, cols)");
  TORCH_CHECK(plane_allowed.scalar_type() == at::kBool && plane_allowed.dim() == 1 && plane_allowed.size(0) == P,
              "contour_candidates: plane_allowed must be bool [P]");
  TORCH_CHECK(texel_mask.scalar_type() == at::kBool && texel_mask.dim() == 2,
              "contour_candidates: texel_mask must be bool [H, W]");
  TORCH_CHECK(texel > 0 && power > 0, "contour_candidates: texel and power must be positive");
  TORCH_CHECK(contour == "exact" || contour == "ellipse" || contour == "ellipse-fit" || contour == "cull",
              "contour_candidates: contour='", contour,
              "' is not implemented; available: 'exact', 'ellipse', 'ellipse-fit' (and 'cull': culling only, for "
              "benchmarks)");
  for (const at::Tensor* t : {&vote_pos, &vote_normal, &vote_irradiance, &vote_plane, &plane_frame, &plane_grid,
                              &plane_allowed, &texel_mask}) {
    TORCH_CHECK(t->device().type() == device, "contour_candidates: all inputs must be on ", device);
  }
}

std::tuple<at::Tensor, at::Tensor, at::Tensor> contour_candidates_cpu(
    const at::Tensor& vote_pos_in, const at::Tensor& vote_normal_in, const at::Tensor& vote_irradiance_in,
    const at::Tensor& vote_plane_in, const at::Tensor& plane_frame_in, const at::Tensor& plane_grid_in,
    const at::Tensor& plane_allowed_in, const at::Tensor& texel_mask_in, double texel, double power,
    c10::string_view contour) {
  check_contour_inputs(vote_pos_in, vote_normal_in, vote_irradiance_in, vote_plane_in, plane_frame_in, plane_grid_in,
                       plane_allowed_in, texel_mask_in, texel, power, std::string(contour), c10::DeviceType::CPU);
  const at::Tensor vote_pos = vote_pos_in.contiguous(), vote_normal = vote_normal_in.contiguous();
  const at::Tensor vote_irr = vote_irradiance_in.contiguous(), vote_plane = vote_plane_in.contiguous();
  const at::Tensor plane_frame = plane_frame_in.contiguous(), plane_grid = plane_grid_in.contiguous();
  const at::Tensor plane_allowed = plane_allowed_in.contiguous(), texel_mask = texel_mask_in.contiguous();
  const int64_t S = vote_pos.size(0), P = plane_frame.size(0), W = texel_mask.size(1);
  const VoteInputs in{vote_pos.data_ptr<float>(), vote_normal.data_ptr<float>(), vote_irr.data_ptr<float>(),
                      vote_plane.data_ptr<int64_t>(), plane_frame.data_ptr<float>(), plane_grid.data_ptr<int64_t>(),
                      plane_allowed.data_ptr<bool>(), S, P};
  const bool* mask = texel_mask.data_ptr<bool>();
  const bool cull_only = contour == "cull";
  const bool ellipse = contour == "ellipse" || contour == "ellipse-fit";
  const double* table = contour == "ellipse" ? cpu_ellipse_table() : nullptr;

  // Fixed blocks of votes, each with its own output, concatenated in block order: the result does not
  // depend on the number of threads.
  const int64_t blocks = (S + kVoteBlock - 1) / kVoteBlock;
  std::vector<std::vector<int64_t>> out_vote(blocks), out_texel(blocks);
  std::vector<int64_t> out_pairs(blocks, 0);
  struct Scratch {
    std::vector<double> corner;               // corner values of one pair's bounding box (dense scan)
    std::vector<int64_t> row_a, row_b, cand;  // row intervals and candidate texels (row march)
    std::vector<int64_t> drawn;               // texels of one pair's ellipse
  };
  for_each_pair<Scratch>(in, [&](const VotePair& q, Scratch& scratch) {
    const Vec3 n_s = q.n_s, n_c = q.n_c;
    const int64_t rows = q.rows, cols = q.cols;
    PairSetup setup;
    if (!setup_pair(q.s, n_s, q.e_target, power, texel, q.origin, q.u, q.v, n_c, rows, cols, &setup)) return;
    ++out_pairs[q.block];
    if (cull_only) return;
    const PairFrame& pf = setup.frame;
    const PairGeometry& g = setup.g;
    const int64_t i0 = setup.i0, i1 = setup.i1, j0 = setup.j0, j1 = setup.j1;
    auto emit = [&](int64_t i, int64_t j) {
      const int64_t flat = (q.row0 + j) * W + (q.col0 + i);
      if (!mask[flat]) return;
      out_vote[q.block].push_back(q.vote);
      out_texel[q.block].push_back(flat);
    };
    if (ellipse) {  // the paper's method: eq. 3 from the vote table (or fitted)
      ellipse_texels(pair_ellipse(setup, table, 0.25 * texel), texel, cols, rows, scratch.drawn);
      for (int64_t flat : scratch.drawn) emit(flat % cols, flat / cols);
      return;
    }
    const int64_t ni = i1 - i0 + 1, nj = j1 - j0 + 1;
    if (ni * nj > kDenseCorners) {
      // Start the march on the corner row nearest the brightest point q (docs/how-it-works.md, "The brightest point").
      const double tilt = sqrt(g.lit_x * g.lit_x + g.lit_y * g.lit_y);
      const double vq = tilt > 1e-12 ? pf.h * max_normalised_irradiance_offset(-dot(n_s, n_c), tilt) : 0.0;
      const double qy = pf.foot_y + (tilt > 1e-12 ? vq * g.lit_y / tilt : 0.0);
      const int64_t js = std::max(j0, std::min(j1, (int64_t)std::llround(qy / texel)));
      std::vector<int64_t>&row_a = scratch.row_a, &row_b = scratch.row_b;
      if (march_rows(g, i0, i1, j0, j1, js, row_a, row_b)) {
        for (int64_t j = j0; j < j1; ++j)
          emit_row(j, row_a[j - j0], row_b[j - j0], row_a[j - j0 + 1], row_b[j - j0 + 1], i0, i1, scratch.cand, emit);
        return;
      }
    }
    std::vector<double>& corner = scratch.corner;
    corner.resize(ni * nj);
    for (int64_t j = 0; j < nj; ++j)
      for (int64_t i = 0; i < ni; ++i) corner[j * ni + i] = corner_value(g, i0 + i, j0 + j);
    for (int64_t j = 0; j + 1 < nj; ++j) {
      for (int64_t i = 0; i + 1 < ni; ++i) {
        const double* c = &corner[j * ni + i];
        if (sign_changes(c[0], c[1], c[ni], c[ni + 1])) emit(i0 + i, j0 + j);
      }
    }
  });
  return join_candidates(out_vote, out_texel, out_pairs, vote_plane.options());
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("contour_candidates", &contour_candidates_cpu); }

}  // namespace torchlight
