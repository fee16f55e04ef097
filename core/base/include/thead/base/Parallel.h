#pragma once
// The one worker pool of batch work (the session batch runner, the model build): items taken in
// order by a few threads, the calling thread among them, with a stop that ends the taking.

#include <cstddef>
#include <functional>

namespace thead::core {

/// Jobs for `jobs` (0: one per core), at most `items` and at least 1.
int workerCount(int jobs, size_t items);

/// Runs work(i) for i in [0, count) on workerCount(jobs, count) threads, the calling thread among
/// them; items are taken in order. Before taking an item a worker asks stop() (when given):
/// once it says true no more items are taken, and those running finish. work must not throw.
/// Returns how many items were taken.
size_t parallelFor(size_t count, int jobs, const std::function<void(size_t)>& work,
                   const std::function<bool()>& stop = {});

}  // namespace thead::core
