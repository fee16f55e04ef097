#include "thead/base/Parallel.h"

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace thead::core {

int workerCount(int jobs, size_t items) {
  const int wanted = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return static_cast<int>(std::min<size_t>(static_cast<size_t>(wanted), std::max<size_t>(1, items)));
}

size_t parallelFor(size_t count, int jobs, const std::function<void(size_t)>& work, const std::function<bool()>& stop) {
  std::atomic<size_t> next{0}, taken{0};
  auto worker = [&] {
    for (;;) {
      if (stop && stop()) return;
      const size_t i = next.fetch_add(1);
      if (i >= count) return;
      ++taken;
      work(i);
    }
  };
  std::vector<std::thread> threads;
  const int n = workerCount(jobs, count);
  for (int j = 1; j < n; ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  return taken.load();
}

}  // namespace thead::core
