// Structured per-request log lines: one line per finished RPC, logfmt style
// (key=value, values with spaces quoted), e.g.
//   ts=2025-01-01T12:00:00.123Z rpc=ComputeDistance mesh=3f2a... sources=1 method=open_boundary
//   cache_hit=true queue_ms=0.02 compute_ms=41.7 ms=52.9 status=OK
#pragma once

#include <iosfwd>
#include <mutex>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace geodesic::service {

class RequestLog {
 public:
  // `sink` may be nullptr (logging off); it must outlive the log.
  explicit RequestLog(std::ostream* sink) : sink_(sink) {}

  // Builds one line; fields appear in the order added.
  class Line {
   public:
    // The line starts with ts=... and then `first_key`=`first_value` (rpc=NAME for a
    // request, event=NAME for a server life-cycle event).
    Line(std::string_view first_key, std::string_view first_value);
    Line& Add(std::string_view key, std::string_view value);
    Line& Add(std::string_view key, double value);
    Line& Add(std::string_view key, std::size_t value);
    Line& Add(std::string_view key, bool value);
    // status=CODE, plus msg="..." when not OK.
    Line& Status(const absl::Status& status);
    const std::string& text() const { return text_; }

   private:
    std::string text_;
  };

  // Writes the line and a newline atomically with respect to other lines.
  void Write(const Line& line);

 private:
  std::ostream* sink_;
  std::mutex mutex_;
};

}  // namespace geodesic::service
