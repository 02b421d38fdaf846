#include "openplace/util/memory.h"

#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "openplace/util/error.h"
#include "openplace/util/parallel.h"

namespace openplace {
namespace {
std::atomic<uint64_t> g_budget{0};
// The name under which users set the budget (SetMemoryBudgetSettingName).
std::string& SettingName() {
  static std::string name = "SetMemoryBudgetBytes";
  return name;
}

// The default budget, and whether the address-space limit set it.
uint64_t DefaultBudget(bool* from_rlimit = nullptr) {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  uint64_t budget =
      pages > 0 && page > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(page) / 2 : uint64_t{8} << 30;
  if (from_rlimit) *from_rlimit = false;
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    const uint64_t of_limit = static_cast<uint64_t>(limit.rlim_cur) / 10 * 8;
    if (of_limit < budget) {
      budget = of_limit;
      if (from_rlimit) *from_rlimit = true;
    }
  }
  return budget;
}

// Where the budget comes from, and how to raise it.
std::string BudgetSource() {
  const std::string& setting = SettingName();
  if (g_budget.load()) return "set by " + setting;
  bool from_rlimit = false;
  DefaultBudget(&from_rlimit);
  return from_rlimit ? "80 % of the address-space limit, ulimit -v: raise that, or set " + setting
                     : "by default half of the physical memory: raise it with " + setting;
}

std::string Gigabytes(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f GB", static_cast<double>(bytes) / 1e9);
  return text;
}
}  // namespace

uint64_t MemoryBudgetBytes() {
  const uint64_t b = g_budget.load();
  return b ? b : DefaultBudget();
}

void SetMemoryBudgetBytes(uint64_t bytes) { g_budget.store(bytes); }

void SetMemoryBudgetSettingName(std::string name) { SettingName() = std::move(name); }

namespace {
std::string OverBudget(uint64_t bytes, uint64_t budget, const std::string& what) {
  return what + " would need " + Gigabytes(bytes) + ", over the memory budget of " + Gigabytes(budget) + " (" +
         BudgetSource() + ")";
}
}  // namespace

void CheckMemoryBudget(uint64_t bytes, const std::string& what) {
  const uint64_t budget = MemoryBudgetBytes();
  if (bytes > budget) throw Error(OverBudget(bytes, budget, what));
}

void CheckMemoryBudget(uint64_t bytes, const std::string& what, const std::filesystem::path& file) {
  const uint64_t budget = MemoryBudgetBytes();
  if (bytes > budget) throw FileError(file.string(), OverBudget(bytes, budget, what));
}

uint64_t ParseByteSize(const std::string& text) {
  double value = 0;
  char unit = 0;
  char extra = 0;
  const int n = std::sscanf(text.c_str(), "%lf%c%c", &value, &unit, &extra);
  Require(n >= 1 && n <= 2 && std::isfinite(value) && value > 0,
          "memory size must be a number with K, M or G (got \"" + text + "\")");
  double scale = 1;
  if (n == 2) {
    switch (unit) {
      case 'k':
      case 'K':
        scale = 1e3;
        break;
      case 'm':
      case 'M':
        scale = 1e6;
        break;
      case 'g':
      case 'G':
        scale = 1e9;
        break;
      case 't':
      case 'T':
        scale = 1e12;
        break;
      default:
        throw Error("memory size must be a number with K, M or G (got \"" + text + "\")");
    }
  }
  const double bytes = value * scale;
  Require(bytes >= 1e6 && bytes <= 1e15, "memory size must be between 1M and 1000T (got \"" + text + "\")");
  return static_cast<uint64_t>(bytes);
}

void AdviseHugePages(void* data, size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

void PrefaultInParallel(void* data, size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  // Below this the threads cost more than they save.
  constexpr size_t kMinBytes = size_t{32} << 20;
  if (bytes < kMinBytes) return;
  const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + page - 1) & ~(page - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(page - 1);
  if (end <= begin) return;
  const unsigned threads = static_cast<unsigned>(std::min(DefaultThreadCount(), 4));
  if (threads < 2) return;
  const uintptr_t chunk = ((end - begin) / threads + page - 1) & ~(page - 1);
  std::vector<std::thread> workers;
  for (unsigned t = 0; t < threads; ++t) {
    const uintptr_t lo = begin + t * chunk, hi = std::min(end, lo + chunk);
    if (lo >= hi) break;
    // Failure (an older kernel) only means that the pages fault later.
    workers.emplace_back([lo, hi] { ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_POPULATE_WRITE); });
  }
  for (std::thread& w : workers) w.join();
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace openplace
