// A progress line on stderr for work that turns out to be slow.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace geodesic::cli {

// Prints "geodesic: <what>..." to stderr if the scope is still running after `delay`, so quick
// runs stay quiet and slow ones show what they are doing. One line per scope, nothing at the end.
class ProgressLine {
 public:
  explicit ProgressLine(std::string what,
                        std::chrono::milliseconds delay = std::chrono::milliseconds(800));
  ~ProgressLine();

  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable done_changed_;
  bool done_ = false;
  std::thread waiter_;
};

}  // namespace geodesic::cli
