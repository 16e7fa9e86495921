#include "core/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace sv {

void ParallelFor(int n, const std::function<void(int)>& work, int max_threads) {
  if (n <= 0) return;
  int threads = max_threads > 0
                    ? max_threads
                    : std::min(8, int(std::max(1u, std::thread::hardware_concurrency())));
  threads = std::min(threads, n);
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex mu;
  int error_index = n;
  std::exception_ptr error;
  auto run = [&] {
    for (int i; !failed.load() && (i = next.fetch_add(1)) < n;) {
      try {
        work(i);
      } catch (...) {
        std::lock_guard lock(mu);
        if (i < error_index) {
          error_index = i;
          error = std::current_exception();
        }
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back(run);
  run();
  for (auto& t : pool)
    t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace sv
