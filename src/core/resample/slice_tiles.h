// The order in which a view's slice is resampled, shared by the Fourier and Hartley paths:
// tiles of 32 x 32 samples, which map to compact patches of the grid that stay in cache while
// the tile's samples, whose kernel footprints overlap, are gathered; the threads take runs of
// tiles. Each tile's grid rows are asked for a tile ahead (the access pattern, w x w short rows
// jumping between planes, is one the hardware prefetchers do not follow): one sample in every
// 3 x 3 of the next tile (3 steps are about 2 grid cells, less than a footprint, so their rows
// cover the tile's), a coarse row every 3 rows of the tile before it, and the first tile of a
// thread's run all at once. Against asking for each sample's rows 8 samples ahead: about 6
// prefetches per sample instead of 50, and none missing at the rows' starts
// (docs/performance.md). Internal.
#pragma once

#include <algorithm>
#include <cstdint>

#include "fvr/threads.h"

namespace fvr::detail {

// Calls row(j, c0, c1) for the columns [c0, c1) of every row j < rows of every tile of a slice
// of `rows` x `cols` samples, in parallel over runs of tiles, and prefetch(j, c) for the samples
// whose grid rows are asked for ahead.
template <typename Prefetch, typename Row>
void for_each_tile_row(long rows, long cols, int threads, const Prefetch& prefetch,
                       const Row& row) {
  constexpr long tile = 32, step = 3, coarse = (tile + step - 1) / step;
  const long tiles1 = (cols + tile - 1) / tile, tiles2 = (rows + tile - 1) / tile;
  const auto prefetch_coarse_row = [&](long t, long r) {
    const long j = (t / tiles1) * tile + step * r + step / 2, c0 = (t % tiles1) * tile;
    if (j >= rows) return;
    for (long c = c0 + step / 2; c < std::min(c0 + tile, cols); c += step) prefetch(j, c);
  };
  parallel_for(tiles1 * tiles2, threads, [&](std::int64_t t0, std::int64_t t1) {
    for (long r = 0; r < coarse; ++r) prefetch_coarse_row(t0, r);
    for (long t = t0; t < t1; ++t) {
      const long j0 = (t / tiles1) * tile, c0 = (t % tiles1) * tile;
      for (long j = j0; j < std::min(j0 + tile, rows); ++j) {
        if ((j - j0) % step == 0 && t + 1 < t1) prefetch_coarse_row(t + 1, (j - j0) / step);
        row(j, c0, std::min(c0 + tile, cols));
      }
    }
  });
}

}  // namespace fvr::detail
