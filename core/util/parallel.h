// Runs independent, indexed pieces of work on a few threads (scene load: the pair geometry of
// every pair of views). Each index writes only its own output slot, so the result is the same as
// a serial loop's, whatever the thread count.
#pragma once

#include <functional>

namespace sv {

// Calls work(i) for i in [0, n) on up to `max_threads` threads (0: the hardware's, at most 8),
// the calling thread among them. Rethrows the exception of the lowest failing index after all
// threads have stopped (indices after a failure may be skipped).
void ParallelFor(int n, const std::function<void(int)>& work, int max_threads = 0);

}  // namespace sv
