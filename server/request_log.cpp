#include "server/request_log.h"

#include <ostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace geodesic::service {
namespace {

bool NeedsQuoting(std::string_view value) {
  if (value.empty()) return true;
  for (char c : value) {
    if (c == ' ' || c == '"' || c == '=' || c == '\\' || c < 0x20) return true;
  }
  return false;
}

void AppendValue(std::string& out, std::string_view value) {
  if (!NeedsQuoting(value)) {
    out.append(value);
    return;
  }
  out.push_back('"');
  for (char c : value) {
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(c);
    } else if (c == '\n') {
      out.append("\\n");
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  out.push_back('"');
}

}  // namespace

RequestLog::Line::Line(std::string_view first_key, std::string_view first_value) {
  text_ = absl::StrCat("ts=",
                       absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(), absl::UTCTimeZone()));
  Add(first_key, first_value);
}

RequestLog::Line& RequestLog::Line::Add(std::string_view key, std::string_view value) {
  text_.push_back(' ');
  text_.append(key);
  text_.push_back('=');
  AppendValue(text_, value);
  return *this;
}

RequestLog::Line& RequestLog::Line::Add(std::string_view key, double value) {
  return Add(key, std::string_view(absl::StrFormat("%.3f", value)));
}

RequestLog::Line& RequestLog::Line::Add(std::string_view key, std::size_t value) {
  return Add(key, std::string_view(absl::StrCat(value)));
}

RequestLog::Line& RequestLog::Line::Add(std::string_view key, bool value) {
  return Add(key, std::string_view(value ? "true" : "false"));
}

RequestLog::Line& RequestLog::Line::Status(const absl::Status& status) {
  Add("status", std::string_view(absl::StatusCodeToString(status.code())));
  if (!status.ok()) Add("msg", std::string_view(status.message().data(), status.message().size()));
  return *this;
}

void RequestLog::Write(const Line& line) {
  if (sink_ == nullptr) return;
  std::lock_guard<std::mutex> lock(mutex_);
  *sink_ << line.text() << '\n';
  sink_->flush();
}

}  // namespace geodesic::service
