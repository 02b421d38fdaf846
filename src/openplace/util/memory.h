#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace openplace {

// Asks the kernel to back [data, data + bytes) with transparent huge pages
// (where THP is in "madvise" mode). Large arrays that are filled once, such
// as the points of a big scan, then take 512x fewer page faults; on this
// project's VMs faults were 40% of a 10-million-point PLY read. No effect
// on small ranges or where unsupported.
void AdviseHugePages(void* data, size_t bytes);

// Makes the kernel back [data, data + bytes) now, from several threads:
// zeroing fresh pages is most of the cost of filling a large new array on
// VMs (2-3 ms per MB on this project's), and it then runs on every core
// instead of inside one thread's first writes. Only for ranges of 32 MB and
// more; no effect where MADV_POPULATE_WRITE is unsupported.
void PrefaultInParallel(void* data, size_t bytes);

// The memory budget: the most that one large allocation (the points of a
// scan, a sampled mesh, a floor's grids) may take. Default: half of the
// physical memory, or 80 % of the address-space limit (ulimit -v) when that
// is lower. A front end sets it from its user's choice.
uint64_t MemoryBudgetBytes();
void SetMemoryBudgetBytes(uint64_t bytes);  // 0 restores the default
// The name of the setting through which a front end's users choose the
// budget ("--max-memory"), for the over-budget messages: "set by NAME",
// "raise it with NAME". Default: SetMemoryBudgetBytes. Set once at start-up,
// before any thread checks the budget.
void SetMemoryBudgetSettingName(std::string name);

// Throws Error before an allocation of `bytes` for `what` that exceeds the
// budget, naming what needed how much and the budget.
void CheckMemoryBudget(uint64_t bytes, const std::string& what);
// The same for work that an input file asks for (its header's counts): a
// FileError naming the file.
void CheckMemoryBudget(uint64_t bytes, const std::string& what, const std::filesystem::path& file);

// "8G", "512M", "2.5G", "1000000" (bytes); throws Error for anything else.
uint64_t ParseByteSize(const std::string& text);

// Resizes an empty vector to n elements, advising huge pages first.
template <typename T>
void ResizeForBulkFill(std::vector<T>& v, size_t n) {
  v.reserve(n);
  if (n > 0) {
    AdviseHugePages(v.data(), n * sizeof(T));
    PrefaultInParallel(v.data(), n * sizeof(T));
  }
  v.resize(n);
}

}  // namespace openplace
