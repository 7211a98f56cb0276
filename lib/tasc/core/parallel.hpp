#pragma once
// Deterministic parallel loop: fn(i) for i in [0, n) over `threads` workers. Work items are taken
// in index order but may finish in any order, so callers write results into slot i, and output
// never depends on the thread count. The first exception thrown by any item is rethrown after all
// workers stop (remaining items are skipped).
#include <cstddef>
#include <functional>

namespace tasc {

// threads == 0 means std::thread::hardware_concurrency().
void parallel_for(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& fn);
unsigned resolve_thread_count(unsigned requested);

}  // namespace tasc
