#include "client/cli/progress.h"

#include <iostream>
#include <utility>

namespace geodesic::cli {

ProgressLine::ProgressLine(std::string what, std::chrono::milliseconds delay) {
  waiter_ = std::thread([this, what = std::move(what), delay] {
    std::unique_lock lock(mutex_);
    if (!done_changed_.wait_for(lock, delay, [this] { return done_; })) {
      std::cerr << "geodesic: " << what << "..." << std::endl;
    }
  });
}

ProgressLine::~ProgressLine() {
  {
    std::lock_guard lock(mutex_);
    done_ = true;
  }
  done_changed_.notify_one();
  waiter_.join();
}

}  // namespace geodesic::cli
