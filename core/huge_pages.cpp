#include "core/huge_pages.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

namespace geodesic {

namespace {

constexpr char kTunable[] = "glibc.malloc.hugetlb";

// Whether the kernel gives huge pages to a mapping that asks (the mode "madvise" or "always";
// "never", or no such file, means it does not).
bool TransparentHugePagesAvailable() {
  std::ifstream enabled("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  if (!std::getline(enabled, modes)) return false;
  return modes.find("[madvise]") != std::string::npos ||
         modes.find("[always]") != std::string::npos;
}

}  // namespace

void ReexecWithMallocHugePages(char** argv) {
  if (const char* off = std::getenv("GEODESIC_HUGE_PAGES");
      off != nullptr && std::string(off) == "0") {
    return;
  }
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string current = tunables != nullptr ? tunables : "";
  // Set already: by the user, or by this function before the exec (which ends the recursion).
  if (current.find(kTunable) != std::string::npos) return;
  if (!TransparentHugePagesAvailable()) return;
  const std::string updated =
      current.empty() ? std::string(kTunable) + "=1" : current + ":" + kTunable + "=1";
  if (setenv("GLIBC_TUNABLES", updated.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // The exec failed (no /proc, say): go on without, and leave the environment as it was, so a
  // child process is not told huge pages were asked for.
  if (tunables != nullptr) {
    setenv("GLIBC_TUNABLES", current.c_str(), 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
}

}  // namespace geodesic
