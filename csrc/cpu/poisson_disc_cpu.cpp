// CPU kernel of torchlight::poisson_disc: dart throwing over candidate points, one plane at a time.
//
// The candidates are taken in the given order, and each is kept unless a kept point of its own plane
// lies closer than the radius. Sampling runs on the host before the points move to any device, so there
// is no CUDA kernel: the work is one pass over the points (about 17 distance tests each at the vote
// density's radius) against a sorted cell grid.
#include <ATen/Parallel.h>
#include <torch/library.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace torchlight {

namespace {

// A candidate in key order, with its cell (the darts land in random order: one record, one cache line).
struct Point {
  float x, y, z;
  int32_t cell;
};

// Squared distance as the neighbour search it replaced summed it, (dx² + dy²) + dz² in float32, so a
// pair on the boundary falls on the same side (x86-64's baseline has no FMA: nothing is contracted).
inline float squared_distance(const Point& a, const Point& b) {
  const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  const float xy = dx * dx + dy * dy;
  return xy + dz * dz;
}

}  // namespace

at::Tensor poisson_disc_cpu(const at::Tensor& position_in, const at::Tensor& plane_in, const at::Tensor& order_in,
                            double radius) {
  TORCH_CHECK(position_in.dim() == 2 && position_in.size(1) == 3, "poisson_disc: position must have shape [N, 3], got ",
              position_in.sizes());
  TORCH_CHECK(position_in.scalar_type() == at::kFloat, "poisson_disc: position must be float32");
  const int64_t count = position_in.size(0);
  TORCH_CHECK(plane_in.dim() == 1 && plane_in.size(0) == count && plane_in.scalar_type() == at::kLong,
              "poisson_disc: plane must be int64 of shape [N]");
  TORCH_CHECK(order_in.dim() == 1 && order_in.size(0) == count && order_in.scalar_type() == at::kLong,
              "poisson_disc: order must be int64 of shape [N]");
  for (const at::Tensor* t : {&position_in, &plane_in, &order_in}) {
    TORCH_CHECK(t->device().is_cpu(), "poisson_disc: all inputs must be on the CPU, got ", t->device());
  }
  TORCH_CHECK(std::isfinite(radius) && radius > 0, "poisson_disc: radius must be a positive number, got ", radius);
  at::Tensor kept = at::zeros({count}, position_in.options().dtype(at::kBool));
  if (count == 0) return kept;
  TORCH_CHECK(at::isfinite(position_in).all().item<bool>(), "poisson_disc: a position is not finite");
  TORCH_CHECK(plane_in.min().item<int64_t>() >= 0, "poisson_disc: plane must be >= 0");
  // A permutation: every index exactly once.
  TORCH_CHECK(order_in.min().item<int64_t>() >= 0 && order_in.max().item<int64_t>() < count &&
                  at::bincount(order_in, {}, count).eq(1).all().item<bool>(),
              "poisson_disc: order must be a permutation of 0..N-1");

  const at::Tensor position = position_in.contiguous(), plane_c = plane_in.contiguous(), order_c = order_in.contiguous();
  const float* pos = position.data_ptr<float>();
  const int64_t* plane = plane_c.data_ptr<int64_t>();
  const int64_t* order = order_c.data_ptr<int64_t>();

  // Cells a little wider than the radius: a pair closer than it (in float32, 2e-7 relative at most from
  // the real distance) is never more than one cell apart along any axis.
  const double width = radius * (1.0 + 1e-5);
  std::vector<int64_t> cell(3 * count);
  int64_t low[3] = {std::numeric_limits<int64_t>::max(), std::numeric_limits<int64_t>::max(),
                    std::numeric_limits<int64_t>::max()};
  int64_t high[3] = {std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::min(),
                     std::numeric_limits<int64_t>::min()};
  int64_t planes = 0;
  for (int64_t i = 0; i < count; ++i) {
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor(static_cast<double>(pos[3 * i + a]) / width);
      TORCH_CHECK(std::fabs(c) < 4e15, "poisson_disc: positions span too many cells of the radius ", radius);
      cell[3 * i + a] = static_cast<int64_t>(c);
      low[a] = std::min(low[a], cell[3 * i + a]);
      high[a] = std::max(high[a], cell[3 * i + a]);
    }
    planes = std::max(planes, plane[i] + 1);
  }
  // Key (plane, x, y, z), z fastest, each cell shifted to >= 1 so that z - 1 and z + 1 stay in its row.
  int64_t span[3];
  long double keys = static_cast<long double>(planes);
  for (int a = 0; a < 3; ++a) {
    span[a] = high[a] - low[a] + 3;
    keys *= static_cast<long double>(span[a]);
  }
  TORCH_CHECK(keys < 4e18L, "poisson_disc: ", planes, " planes over ", span[0], " x ", span[1], " x ", span[2],
              " cells do not fit a 64-bit cell key (the radius ", radius, " is too small for the scene)");
  at::Tensor key_tensor = at::empty({count}, plane_in.options());
  int64_t* key = key_tensor.data_ptr<int64_t>();
  for (int64_t i = 0; i < count; ++i) {
    key[i] = ((plane[i] * span[0] + cell[3 * i] - low[0] + 1) * span[1] + cell[3 * i + 1] - low[1] + 1) * span[2] +
             cell[3 * i + 2] - low[2] + 1;
  }
  const at::Tensor sorted_index = std::get<1>(at::sort(key_tensor, /*stable=*/std::optional<bool>(true), /*dim=*/0));
  const int64_t* by_key = sorted_index.data_ptr<int64_t>();

  // Points in key order, each with its cell.
  TORCH_CHECK(count < (int64_t{1} << 31) - 1, "poisson_disc: more than 2^31 candidates");
  std::vector<Point> point(count);
  std::vector<int32_t> rank(count);
  std::vector<int64_t> cell_key;
  std::vector<int32_t> cell_start;
  for (int64_t s = 0; s < count; ++s) {
    const int64_t i = by_key[s];
    if (s == 0 || key[i] != cell_key.back()) {
      cell_key.push_back(key[i]);
      cell_start.push_back(static_cast<int32_t>(s));
    }
    point[s] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], static_cast<int32_t>(cell_key.size() - 1)};
    rank[i] = static_cast<int32_t>(s);
  }
  const int64_t cells = static_cast<int64_t>(cell_key.size());
  cell_start.push_back(static_cast<int32_t>(count));
  // Each occupied cell's 3 x 3 rows of neighbours: for each (dx, dy), the points of cells z - 1 .. z + 1,
  // which are contiguous in key order. A row's keys grow with the cell's, so one merge walk per (dx, dy)
  // finds them all.
  struct Rows {
    int32_t begin[9], end[9];
  };
  std::vector<Rows> rows(cells);
  at::parallel_for(0, 9, 1, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t offset = ((r / 3 - 1) * span[1] + (r % 3 - 1)) * span[2];
      int64_t first = 0, last = 0;
      for (int64_t c = 0; c < cells; ++c) {
        const int64_t middle = cell_key[c] + offset;
        while (first < cells && cell_key[first] < middle - 1) ++first;
        last = std::max(last, first);
        while (last < cells && cell_key[last] <= middle + 1) ++last;
        rows[c].begin[r] = cell_start[first];
        rows[c].end[r] = cell_start[last];
      }
    }
  });

  // Dart throwing in the given order (the neighbour search it replaced used d² < r², r in float32).
  const float r32 = static_cast<float>(radius);
  const float limit = r32 * r32;
  std::vector<char> taken(count, 0);
  for (int64_t k = 0; k < count; ++k) {
    const int32_t s = rank[order[k]];
    const Point p = point[s];
    const Rows& near = rows[p.cell];
    bool free = true;
    for (int r = 0; r < 9 && free; ++r) {
      for (int32_t t = near.begin[r]; t < near.end[r]; ++t) {
        if (taken[t] && squared_distance(p, point[t]) < limit) {
          free = false;
          break;
        }
      }
    }
    taken[s] = free;
  }
  bool* out = kept.data_ptr<bool>();
  for (int64_t s = 0; s < count; ++s) out[by_key[s]] = taken[s];
  return kept;
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("poisson_disc", &poisson_disc_cpu); }

}  // namespace torchlight
