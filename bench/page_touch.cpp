// What touching new memory costs on this machine (docs/performance.md §5): maps fresh
// anonymous memory, writes one byte per page and prints the time per page, then does
// the same on memory already touched once. Usage: quadsim_page_touch [MiB] [rounds]
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace {

double touch_us_per_page(char* memory, std::size_t bytes, std::size_t page) {
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < bytes; i += page) memory[i] = static_cast<char>(i);
  const std::chrono::duration<double, std::micro> took = std::chrono::steady_clock::now() - start;
  return took.count() / static_cast<double>(bytes / page);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t mib = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 16;
  const int rounds = argc > 2 ? std::atoi(argv[2]) : 9;
  if (mib == 0 || rounds <= 0) {
    std::fprintf(stderr, "usage: quadsim_page_touch [MiB > 0] [rounds > 0]\n");
    return 2;
  }
  const std::size_t bytes = mib << 20, page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  std::vector<double> fresh, reused;
  for (int r = 0; r < rounds; ++r) {
    void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) {
      std::perror("mmap");
      return 1;
    }
    char* memory = static_cast<char*>(p);
    fresh.push_back(touch_us_per_page(memory, bytes, page));
    reused.push_back(touch_us_per_page(memory, bytes, page));
    ::munmap(p, bytes);
  }
  std::printf("first touch of a %zu-byte page: %.3f us (median of %d rounds of %zu MiB)\n", page, median(fresh),
              rounds, mib);
  std::printf("touch of a page already in use: %.3f us\n", median(reused));
  return 0;
}
