// How a tick's due sessions of one model are split across generation threads
// (scheduler.h): contiguous ranges of near-equal rows, since a session's cost
// is its number of chains (a multi-path session in a style transition runs
// the paths of both sides) and the tick waits for its slowest shard.
#ifndef STYLEMOTION_SERVER_SHARD_SPLIT_H_
#define STYLEMOTION_SERVER_SHARD_SPLIT_H_

#include <cassert>
#include <cstdint>

#include "absl/types/span.h"

namespace stylemotion::server {

// Splits items 0..n-1 with `weights` into ends.size() contiguous, non-empty
// ranges: range k is [k == 0 ? 0 : ends[k - 1], ends[k]). An item joins range
// k while its weight's midpoint lies before (k + 1) / shards of the total.
// Needs 1 <= ends.size() <= weights.size().
inline void SplitByWeight(absl::Span<const int> weights, absl::Span<int> ends) {
  const int n = static_cast<int>(weights.size());
  const int shards = static_cast<int>(ends.size());
  assert(shards >= 1 && shards <= n);
  int64_t total = 0;
  for (int w : weights) total += w;
  int end = 0;
  int64_t sum = 0;  // weight of items [0, end)
  for (int k = 0; k + 1 < shards; ++k) {
    // Twice the target, so that "midpoint before target" stays in integers.
    const int64_t target2 = 2 * total * (k + 1) / shards;
    const int min_end = end + 1, max_end = n - (shards - 1 - k);
    while (end < max_end &&
           (end < min_end || 2 * sum + weights[end] < target2)) {
      sum += weights[end++];
    }
    ends[k] = end;
  }
  ends[shards - 1] = n;
}

}  // namespace stylemotion::server

#endif  // STYLEMOTION_SERVER_SHARD_SPLIT_H_
