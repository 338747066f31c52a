// The child of process_memory_test: allocates and touches the number of MiB given as its
// argument inside its measured window, holds them for 100 ms, and reports what it did.
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "bench/process_memory.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::size_t mib = std::strtoul(argv[1], nullptr, 10);
  auto window = geodesic::bench::MeasuredWindow::FromEnvironment();
  if (!window.ok()) {
    std::cerr << window.status().message() << "\n";
    return 2;
  }
  if (!window->Begin().ok()) return 1;
  {
    std::vector<char> block(mib << 20);
    // Touch every page, so it is resident; volatile so the writes are not optimised away.
    volatile char* bytes = block.data();
    for (std::size_t i = 0; i < block.size(); i += 4096) bytes[i] = 1;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!window->End().ok()) return 1;
  return window->Report("allocated " + std::to_string(mib) + "\n").ok() ? 0 : 1;
}
