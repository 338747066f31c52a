#include "core/huge_pages.h"

#include <cstdio>
#include <fstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace geodesic {
namespace {

// The probe's one line, run with `environment` (assignments for env(1), which starts from an
// environment without GLIBC_TUNABLES and GEODESIC_HUGE_PAGES).
std::string RunProbe(const std::string& environment) {
  const std::string command = absl::StrCat("env -u GLIBC_TUNABLES -u GEODESIC_HUGE_PAGES ",
                                           environment, " ", HUGE_PAGES_PROBE);
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  char line[4096] = {};
  const bool read = std::fgets(line, sizeof(line), pipe) != nullptr;
  pclose(pipe);
  return read ? line : "";
}

bool KernelGivesHugePages() {
  std::ifstream enabled("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes;
  std::getline(enabled, modes);
  return modes.find("[madvise]") != std::string::npos ||
         modes.find("[always]") != std::string::npos;
}

// The pid the probe started with and the one it ended with, from its line.
std::pair<std::string, std::string> Pids(const std::string& line) {
  auto field = [&](const std::string& name) {
    const std::size_t at = line.find(name + "=");
    if (at == std::string::npos) return std::string();
    const std::size_t begin = at + name.size() + 1;
    return line.substr(begin, line.find(' ', begin) - begin);
  };
  return {field("started"), field("pid")};
}

TEST(HugePagesTest, TheBinaryRunsAgainInTheSameProcessWithTheTunableAdded) {
  const std::string line = RunProbe("");
  ASSERT_FALSE(line.empty());
  const auto [started, now] = Pids(line);
  EXPECT_EQ(started, now) << line;  // exec keeps the pid: supervisors see one process
  if (KernelGivesHugePages()) {
    EXPECT_NE(line.find("tunables=glibc.malloc.hugetlb=1\n"), std::string::npos) << line;
  } else {
    EXPECT_NE(line.find("tunables=(unset)"), std::string::npos) << line;
  }
}

TEST(HugePagesTest, OtherTunablesAreKept) {
  const std::string line = RunProbe("GLIBC_TUNABLES=glibc.malloc.arena_max=2");
  const std::string expected = KernelGivesHugePages()
                                   ? "tunables=glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1\n"
                                   : "tunables=glibc.malloc.arena_max=2\n";
  EXPECT_NE(line.find(expected), std::string::npos) << line;
}

TEST(HugePagesTest, TheUsersOwnChoiceStands) {
  EXPECT_NE(
      RunProbe("GLIBC_TUNABLES=glibc.malloc.hugetlb=0").find("tunables=glibc.malloc.hugetlb=0\n"),
      std::string::npos);
  EXPECT_NE(RunProbe("GEODESIC_HUGE_PAGES=0").find("tunables=(unset)"), std::string::npos);
}

}  // namespace
}  // namespace geodesic
