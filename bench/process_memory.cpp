#include "bench/process_memory.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"

extern char** environ;

namespace geodesic::bench {
namespace {

using Clock = std::chrono::steady_clock;

// A "Vm...:  123 kB" line of /proc/PID/status, in bytes; 0 when absent.
std::size_t StatusFieldBytes(const std::string& status_path, const std::string& field) {
  std::ifstream in(status_path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) != 0) continue;
    std::istringstream words(line.substr(field.size() + 1));
    std::size_t kib = 0;
    words >> kib;
    return kib * 1024;
  }
  return 0;
}

// The resident size from an open /proc/PID/statm (second field, in pages). pread at offset 0
// re-reads the current value without reopening the file, so a sample costs one system call.
std::size_t StatmResidentBytes(int statm_fd) {
  char buffer[128];
  const ssize_t n = ::pread(statm_fd, buffer, sizeof buffer - 1, 0);
  if (n <= 0) return 0;
  buffer[n] = '\0';
  unsigned long long size = 0, resident = 0;
  if (std::sscanf(buffer, "%llu %llu", &size, &resident) != 2) return 0;
  return static_cast<std::size_t>(resident) * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

bool WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::size_t CurrentRssBytes() { return StatusFieldBytes("/proc/self/status", "VmRSS"); }

absl::StatusOr<ChildMeasurement> RunMeasuredChild(const std::vector<std::string>& argv,
                                                  const ChildMeasureOptions& options) {
  if (argv.empty()) return absl::InvalidArgumentError("RunMeasuredChild: empty argv");
  int to_parent[2], to_child[2];
  if (::pipe2(to_parent, O_CLOEXEC) != 0) return absl::InternalError("pipe2 failed");
  if (::pipe2(to_child, O_CLOEXEC) != 0) {
    ::close(to_parent[0]);
    ::close(to_parent[1]);
    return absl::InternalError("pipe2 failed");
  }
  // Everything the child needs is built before fork: between fork and exec only
  // async-signal-safe calls are allowed.
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, kMeasureFdsVariable, std::strlen(kMeasureFdsVariable)) != 0) {
      env_strings.emplace_back(*e);
    }
  }
  env_strings.push_back(
      absl::StrFormat("%s=%d,%d", kMeasureFdsVariable, to_parent[1], to_child[0]));
  std::vector<char*> env_pointers, arg_pointers;
  for (std::string& s : env_strings) env_pointers.push_back(s.data());
  env_pointers.push_back(nullptr);
  std::vector<std::string> args = argv;
  for (std::string& s : args) arg_pointers.push_back(s.data());
  arg_pointers.push_back(nullptr);

  const pid_t pid = ::fork();
  if (pid < 0) return absl::InternalError("fork failed");
  if (pid == 0) {
    // The child's ends must survive exec: clear their close-on-exec flag.
    ::fcntl(to_parent[1], F_SETFD, 0);
    ::fcntl(to_child[0], F_SETFD, 0);
    ::execve(arg_pointers[0], arg_pointers.data(), env_pointers.data());
    ::_exit(127);
  }
  ::close(to_parent[1]);
  ::close(to_child[0]);
  const int from_child = to_parent[0], control = to_child[1];
  const std::string proc = absl::StrFormat("/proc/%d", pid);
  const int statm_fd = ::open((proc + "/statm").c_str(), O_RDONLY | O_CLOEXEC);

  ChildMeasurement m;
  enum class Phase { kBeforeReady, kInWindow, kAfterDone } phase = Phase::kBeforeReady;
  double rss_sum = 0;
  std::size_t largest_sample = 0;
  auto sample = [&]() {
    const std::size_t rss = statm_fd >= 0 ? StatmResidentBytes(statm_fd) : 0;
    if (rss == 0) return;
    rss_sum += static_cast<double>(rss);
    largest_sample = std::max(largest_sample, rss);
    ++m.samples;
  };
  Clock::time_point window_start, next_sample;
  std::string pending;  // protocol text not yet consumed
  std::string failure;
  char buffer[4096];
  for (;;) {
    timespec timeout{};
    timespec* timeout_pointer = nullptr;  // wait without limit outside the window
    if (phase == Phase::kInWindow) {
      const auto wait = std::max(Clock::duration::zero(), next_sample - Clock::now());
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
      timeout.tv_sec = static_cast<time_t>(ns / 1000000000);
      timeout.tv_nsec = static_cast<long>(ns % 1000000000);
      timeout_pointer = &timeout;
    }
    pollfd fd{from_child, POLLIN, 0};
    const int ready = ::ppoll(&fd, 1, timeout_pointer, nullptr);
    if (ready < 0 && errno == EINTR) continue;
    if (phase == Phase::kInWindow && Clock::now() >= next_sample) {
      sample();
      next_sample += options.sample_interval;
      // A parent that fell behind (busy machine) resumes the schedule instead of bursting.
      if (next_sample < Clock::now()) next_sample = Clock::now() + options.sample_interval;
    }
    if (ready <= 0) continue;
    const ssize_t n = ::read(from_child, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the child closed its end: it exited
    pending.append(buffer, static_cast<std::size_t>(n));
    if (phase == Phase::kAfterDone) {
      m.report += pending;
      pending.clear();
      continue;
    }
    std::size_t newline;
    while (phase != Phase::kAfterDone && (newline = pending.find('\n')) != std::string::npos) {
      const std::string line = pending.substr(0, newline);
      pending.erase(0, newline + 1);
      if (phase == Phase::kBeforeReady && line == "ready") {
        m.baseline_rss_bytes = StatusFieldBytes(proc + "/status", "VmRSS");
        m.loading_peak_rss_bytes = StatusFieldBytes(proc + "/status", "VmHWM");
        // "5" resets VmHWM to the current RSS (Linux >= 4.0, proc(5)).
        const int clear = ::open((proc + "/clear_refs").c_str(), O_WRONLY | O_CLOEXEC);
        m.peak_from_high_water_mark = clear >= 0 && ::write(clear, "5", 1) == 1;
        if (clear >= 0) ::close(clear);
        window_start = Clock::now();
        next_sample = window_start + options.sample_interval;
        sample();
        phase = Phase::kInWindow;
        if (!WriteAll(control, "go\n", 3)) failure = "cannot answer the child";
      } else if (phase == Phase::kInWindow && line == "done") {
        m.window_seconds = std::chrono::duration<double>(Clock::now() - window_start).count();
        sample();
        const std::size_t hwm = StatusFieldBytes(proc + "/status", "VmHWM");
        m.peak_rss_bytes =
            m.peak_from_high_water_mark ? std::max(hwm, largest_sample) : largest_sample;
        phase = Phase::kAfterDone;
        if (!WriteAll(control, "exit\n", 5)) failure = "cannot answer the child";
        m.report += pending;
        pending.clear();
      } else {
        failure = "unexpected message from the child: " + line;
      }
    }
  }
  ::close(from_child);
  ::close(control);
  if (statm_fd >= 0) ::close(statm_fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  m.average_rss_bytes = m.samples > 0 ? rss_sum / static_cast<double>(m.samples) : 0;
  if (!failure.empty()) return absl::InternalError(failure);
  if (phase != Phase::kAfterDone) {
    return absl::InternalError(absl::StrFormat(
        "%s ended before its measured computation finished (wait status %d)", argv[0], status));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return absl::InternalError(
        absl::StrFormat("%s failed (wait status %d); report: %s", argv[0], status, m.report));
  }
  return m;
}

absl::StatusOr<MeasuredWindow> MeasuredWindow::FromEnvironment() {
  const char* value = std::getenv(kMeasureFdsVariable);
  int write_fd = -1, read_fd = -1;
  if (value == nullptr || std::sscanf(value, "%d,%d", &write_fd, &read_fd) != 2 || write_fd < 0 ||
      read_fd < 0) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "%s is not set: this mode runs only as a measured child process", kMeasureFdsVariable));
  }
  // Programs the child might start must not inherit the protocol.
  ::unsetenv(kMeasureFdsVariable);
  ::fcntl(write_fd, F_SETFD, FD_CLOEXEC);
  ::fcntl(read_fd, F_SETFD, FD_CLOEXEC);
  return MeasuredWindow(write_fd, read_fd);
}

absl::Status MeasuredWindow::Exchange(const char* say, const char* expect) {
  if (!WriteAll(write_fd_, say, std::strlen(say))) {
    return absl::InternalError("cannot write to the measuring parent");
  }
  std::string line;
  char c;
  for (;;) {
    const ssize_t n = ::read(read_fd_, &c, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return absl::InternalError("the measuring parent went away");
    if (c == '\n') break;
    line += c;
  }
  if (line != expect) {
    return absl::InternalError("unexpected answer from the measuring parent: " + line);
  }
  return absl::OkStatus();
}

absl::Status MeasuredWindow::Begin() { return Exchange("ready\n", "go"); }

absl::Status MeasuredWindow::End() { return Exchange("done\n", "exit"); }

absl::Status MeasuredWindow::Report(const std::string& text) {
  if (!WriteAll(write_fd_, text.data(), text.size())) {
    return absl::InternalError("cannot write to the measuring parent");
  }
  return absl::OkStatus();
}

}  // namespace geodesic::bench
