// A program that starts as the geodesic binaries do (core/huge_pages.h) and prints what it then
// runs with: its pid before the exec (passed on in an argument), its pid and GLIBC_TUNABLES.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/huge_pages.h"

int main(int argc, char** argv) {
  // The first start adds its pid to the arguments, which the re-executed image then sees.
  if (argc == 1) {
    const std::string self = std::to_string(getpid());
    char* with_pid[] = {argv[0], const_cast<char*>(self.c_str()), nullptr};
    geodesic::ReexecWithMallocHugePages(with_pid);
    argv = with_pid;
    argc = 2;
  } else {
    geodesic::ReexecWithMallocHugePages(argv);
  }
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::printf("started=%s pid=%d tunables=%s\n", argv[1], static_cast<int>(getpid()),
              tunables != nullptr ? tunables : "(unset)");
  return 0;
}
