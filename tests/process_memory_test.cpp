#include "bench/process_memory.h"

#include <cstdlib>

#include "gtest/gtest.h"

namespace geodesic::bench {
namespace {

constexpr double kMiB = 1024.0 * 1024.0;

TEST(ProcessMemoryTest, MeasuresWhatTheChildAllocatesInItsWindow) {
  ChildMeasureOptions options;
  options.sample_interval = std::chrono::microseconds(500);
  absl::StatusOr<ChildMeasurement> m = RunMeasuredChild({PROCESS_MEMORY_TEST_CHILD, "64"}, options);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->report, "allocated 64\n");
  EXPECT_TRUE(m->peak_from_high_water_mark);
  // 64 MiB were resident at once on top of the baseline; the child itself is small.
  EXPECT_GE(static_cast<double>(m->peak_rss_bytes - m->baseline_rss_bytes), 63 * kMiB);
  EXPECT_LT(static_cast<double>(m->baseline_rss_bytes), 60 * kMiB);
  // The block was held for 100 ms of a window a little longer than that: the average lies
  // between the baseline and the peak, well above the baseline.
  EXPECT_GE(m->window_seconds, 0.1);
  EXPECT_GE(m->samples, 3u);
  EXPECT_GT(m->average_rss_bytes, static_cast<double>(m->baseline_rss_bytes) + 16 * kMiB);
  EXPECT_LE(m->average_rss_bytes, static_cast<double>(m->peak_rss_bytes));
  // The loading peak is that of the child's own image, not of the forked parent.
  EXPECT_LT(static_cast<double>(m->loading_peak_rss_bytes), 60 * kMiB);
}

TEST(ProcessMemoryTest, AChildThatNeverOpensItsWindowIsAnError) {
  absl::StatusOr<ChildMeasurement> m = RunMeasuredChild({"/bin/true"});
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInternal);
}

TEST(ProcessMemoryTest, AMissingProgramIsAnError) {
  absl::StatusOr<ChildMeasurement> m = RunMeasuredChild({"/nonexistent/program"});
  EXPECT_FALSE(m.ok());
}

TEST(ProcessMemoryTest, TheWindowNeedsTheMeasuringParent) {
  ::unsetenv(kMeasureFdsVariable);
  EXPECT_EQ(MeasuredWindow::FromEnvironment().status().code(),
            absl::StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace geodesic::bench
