#pragma once
#include <cstddef>
#include <functional>

namespace openplace {

// Number of worker threads to use when an option says 0 ("all cores").
int DefaultThreadCount();

// Calls fn(i) for i in [0, n) on up to `threads` threads (0 = all cores),
// handing out indices dynamically. Exceptions thrown by fn are rethrown (the
// first one) after all workers stop. Results must be written by index so the
// outcome does not depend on scheduling.
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& fn);

}  // namespace openplace
