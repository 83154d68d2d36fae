// What the CPU vote kernels share: their loop over (vote, plane) pairs, and their output (per-block lists
// of (vote, flat texel) joined into tensors, in block order: by vote, then plane, row, column).
#pragma once

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "contour_math.h"

#include <algorithm>
#include <tuple>
#include <vector>

namespace torchlight {

constexpr int64_t kVoteBlock = 64;  // votes per block of output (blocks run in parallel)

// The vote points and planes as the kernels read them (float32 positions, int64 grids).
struct VoteInputs {
  const float* pos;      // [S, 3]
  const float* nrm;      // [S, 3]
  const float* irr;      // [S] target E_s
  const int64_t* own;    // [S] each vote's own plane
  const float* frame;    // [P, 4, 3] origin, u, v, normal
  const int64_t* grid;   // [P, 4] row0, col0, rows, cols
  const bool* allowed;   // [P]
  int64_t S, P;
};

// One (vote, plane) pair: the vote, its block (which output list it writes), and the plane's frame and grid.
struct VotePair {
  int64_t block, vote;
  Vec3 s, n_s, origin, u, v, n_c;
  double e_target;
  int64_t row0, col0, rows, cols;
};

// Calls visit(pair, scratch) for every lit vote and every allowed plane but its own, blocks of votes in
// parallel; each thread has its own Scratch (the kernel's buffers). Returns the number of blocks.
template <typename Scratch, typename Visit>
inline int64_t for_each_pair(const VoteInputs& in, Visit&& visit) {
  const int64_t blocks = (in.S + kVoteBlock - 1) / kVoteBlock;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    Scratch scratch;
    for (int64_t b = b0; b < b1; ++b) {
      for (int64_t sv = b * kVoteBlock; sv < std::min(in.S, (b + 1) * kVoteBlock); ++sv) {
        if (!(in.irr[sv] > 0.0)) continue;
        for (int64_t p = 0; p < in.P; ++p) {
          if (p == in.own[sv] || !in.allowed[p]) continue;
          const float* f = in.frame + 12 * p;
          const int64_t* g = in.grid + 4 * p;
          const VotePair pair{b, sv, make_vec3(in.pos + 3 * sv), make_vec3(in.nrm + 3 * sv), make_vec3(f), make_vec3(f + 3),
                              make_vec3(f + 6), make_vec3(f + 9), (double)in.irr[sv], g[0], g[1], g[2], g[3]};
          visit(pair, scratch);
        }
      }
    }
  });
  return blocks;
}

inline std::tuple<at::Tensor, at::Tensor, at::Tensor> join_candidates(const std::vector<std::vector<int64_t>>& votes,
                                                                      const std::vector<std::vector<int64_t>>& texels,
                                                                      const std::vector<int64_t>& pairs,
                                                                      const at::TensorOptions& options) {
  int64_t total = 0, pair_count = 0;
  for (size_t b = 0; b < votes.size(); ++b) {
    total += (int64_t)votes[b].size();
    pair_count += pairs[b];
  }
  at::Tensor vote_index = at::empty({total}, options), texel_index = at::empty({total}, options);
  int64_t at_ = 0;
  for (size_t b = 0; b < votes.size(); ++b) {
    std::copy(votes[b].begin(), votes[b].end(), vote_index.data_ptr<int64_t>() + at_);
    std::copy(texels[b].begin(), texels[b].end(), texel_index.data_ptr<int64_t>() + at_);
    at_ += (int64_t)votes[b].size();
  }
  return {vote_index, texel_index, at::full({}, pair_count, options)};
}

}  // namespace torchlight
