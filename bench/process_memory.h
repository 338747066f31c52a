// Measured memory and time of one computation, run in a child process of its own.
//
// The parent starts the child (a benchmark program re-executing itself with its own arguments)
// and talks to it over two pipes, whose descriptors it passes in the environment variable
// kMeasureFdsVariable:
//
//   child:  loads its input, then MeasuredWindow::Begin()  -> "ready"
//   parent: reads VmRSS (the baseline) and VmHWM (the loading peak), resets the peak (writes 5 to
//   /proc/PID/clear_refs),
//           starts the clock, answers "go"
//   child:  computes; MeasuredWindow::End()                -> "done"
//   parent: stops the clock, reads VmHWM (the peak since the reset), answers "exit"
//   child:  writes its results with MeasuredWindow::Report(), exits
//
// Between "go" and "done" the parent samples the resident set size of the child
// (/proc/PID/statm, resident pages x page size) every sample_interval. All sizes are of the
// WHOLE child process: code, libraries, heap, the loaded input and what the computation adds;
// baseline_rss_bytes is what was resident before the computation, so the computation's own
// share is the difference.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace geodesic::bench {

// "WRITE_FD,READ_FD" as seen by the child.
inline constexpr const char* kMeasureFdsVariable = "GEODESIC_MEASURE_FDS";

struct ChildMeasureOptions {
  // Interval between two RSS samples during the computation.
  std::chrono::microseconds sample_interval{1000};
};

struct ChildMeasurement {
  // VmRSS when the child said "ready": after loading its input, before computing.
  std::size_t baseline_rss_bytes = 0;
  // Mean of the RSS samples from "go" to "done" (one at each end, and one per interval).
  double average_rss_bytes = 0;
  // Peak RSS from "go" to "done": VmHWM after the reset at "go"; when the kernel refuses the
  // reset, the largest sample (peak_from_high_water_mark is false then).
  std::size_t peak_rss_bytes = 0;
  bool peak_from_high_water_mark = false;
  // VmHWM when the child said "ready": the peak while it loaded its input. (Not wait4's
  // ru_maxrss: Linux carries the forked copy of the parent's pages over exec into it.)
  std::size_t loading_peak_rss_bytes = 0;
  std::size_t samples = 0;
  double window_seconds = 0;  // wall time from "go" to "done", as the parent saw it
  std::string report;         // what the child passed to MeasuredWindow::Report
};

// Runs `argv` (argv[0] is the program path) as a measured child and waits for it. The child's
// stdout and stderr are the parent's. Internal when the child fails to start, exits before
// "done", or exits with a non-zero status (the message has its report so far).
absl::StatusOr<ChildMeasurement> RunMeasuredChild(const std::vector<std::string>& argv,
                                                  const ChildMeasureOptions& options = {});

// The child's side of the protocol.
class MeasuredWindow {
 public:
  // FailedPrecondition when kMeasureFdsVariable is not set (the program was not started by
  // RunMeasuredChild).
  static absl::StatusOr<MeasuredWindow> FromEnvironment();

  // Blocks until the parent has taken the baseline and started sampling.
  absl::Status Begin();
  // Blocks until the parent has read the peak.
  absl::Status End();
  // Text for ChildMeasurement::report; call after End, any number of times.
  absl::Status Report(const std::string& text);

 private:
  MeasuredWindow(int write_fd, int read_fd) : write_fd_(write_fd), read_fd_(read_fd) {}
  absl::Status Exchange(const char* say, const char* expect);
  int write_fd_;
  int read_fd_;
};

// VmRSS of this process, in bytes (0 when /proc is not readable).
std::size_t CurrentRssBytes();

}  // namespace geodesic::bench
