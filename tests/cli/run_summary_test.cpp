// The end-of-run summary, its JSON form and the progress bar's text (src/cli/run_summary.hpp),
// and the log that keeps the warnings for it (src/cli/warning_log.hpp).
#include "cli/run_summary.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/warning_log.hpp"

namespace probedeform {
namespace {

TEST(ProgressLine, CoversTheWholeSequence) {
  ProgressState state;
  state.frames = 4;
  state.frame_index = 2;  // frames 1 and 2 are done, 3 is half done: 62.5% of the run
  state.frame = 3;
  state.frame_fraction = 0.5;
  state.points_done = 2'500'000;
  state.seconds = 5.0;
  // 5 s for 62.5%: 3 s to go. The bar is 30 wide, 18 of it filled (62.5% of 30, rounded down).
  EXPECT_EQ(progress_line(state), "frame 3 [" + std::string(18, '#') + std::string(12, '-') +
                                      "] 2/4 frames   62%  500.00k points/s  ETA 0:03");
}

TEST(ProgressLine, NothingToScaleBeforeAnyWork) {
  ProgressState state;
  state.frames = 48;
  EXPECT_EQ(progress_line(state), "frame 1 [" + std::string(30, '-') + "] 0/48 frames    0%  0 points/s  ETA --:--");
}

TEST(ProgressLine, ASingleFileAndTheEnd) {
  ProgressState state;
  state.frames = 1;
  state.frame = 2.5;
  state.frame_fraction = 1.0;
  state.points_done = 10;
  state.seconds = 2.0;
  EXPECT_EQ(progress_line(state), "frame 2.5 [" + std::string(30, '#') + "] 0/1 frames  100%  5 points/s  ETA 0:00");
  state.frame_fraction = 7.0;  // never beyond the end
  EXPECT_NE(progress_line(state).find("100%"), std::string::npos);
}

TEST(FormatDuration, MinutesThenHours) {
  EXPECT_EQ(format_duration(0.4), "0:00");
  EXPECT_EQ(format_duration(42), "0:42");
  EXPECT_EQ(format_duration(725), "12:05");
  EXPECT_EQ(format_duration(3723), "1:02:03");
  EXPECT_EQ(format_duration(-3), "0:00");
}

TEST(Progress, SaysNothingUnlessEnabled) {
  std::ostringstream out;
  Progress progress(out, false, 3);
  progress.start_frame(1, 100);
  progress.advance(100);
  progress.finish();
  EXPECT_EQ(out.str(), "");
}

TEST(Progress, DrawsInPlaceAndClearsAtTheEnd) {
  std::ostringstream out;
  Progress progress(out, true, 2);
  progress.start_frame(7, 100);
  progress.start_frame(8, 100);  // frame 7 done
  progress.finish();
  const std::string text = out.str();
  EXPECT_EQ(text.rfind("\rframe 7 [", 0), 0u) << text;
  EXPECT_NE(text.find("\rframe 8 [" + std::string(15, '#')), std::string::npos) << text;  // half the run
  EXPECT_NE(text.find("1/2 frames"), std::string::npos) << text;
  EXPECT_EQ(text.substr(text.size() - 4), "\r\033[K");
  EXPECT_EQ(text.find('\n'), std::string::npos);
}

TEST(SummaryJson, HoldsTheReportsKeys) {
  RunSummary summary("deformed");
  summary.add_frame(100);
  summary.add_frame(50);
  RunReport report{"points",     "simd",      "simd (avx2, 2 threads)", {"a.1.ply", "a.2.ply"}, {"a.ply: 1 point ..."},
                   std::nullopt, std::nullopt};
  auto object = nlohmann::json::parse(summary_json(summary, report));
  EXPECT_EQ(object["frames"], 2);
  EXPECT_EQ(object["points"], 150);
  EXPECT_GE(object["seconds"].get<double>(), 0.0);
  EXPECT_EQ(object["backend"], "simd");
  EXPECT_EQ(object["backend_description"], "simd (avx2, 2 threads)");
  EXPECT_EQ(object["deformer"], "points");
  EXPECT_EQ(object["outputs"], nlohmann::json::array({"a.1.ply", "a.2.ply"}));
  EXPECT_EQ(object["warnings"], nlohmann::json::array({"a.ply: 1 point ..."}));
  EXPECT_TRUE(object["check"].is_null());
  EXPECT_TRUE(object["gpu"].is_null());  // not the Vulkan backend
  report.check = CheckResult{false, 2e-3, 1e-5, "vulkan (llvmpipe)", {}};
  object = nlohmann::json::parse(summary_json(summary, report));
  EXPECT_EQ(object["check"]["passed"], false);
  EXPECT_EQ(object["check"]["largest_deviation"], 2e-3);
  EXPECT_EQ(object["check"]["compared"], "vulkan (llvmpipe)");
  // A file name that is not UTF-8 is replaced, not a reason to fail after the work.
  report.outputs = {std::string("bad\xff.ply")};
  EXPECT_NO_THROW(nlohmann::json::parse(summary_json(summary, report)));
  // The Vulkan backend's transfers, where it ran.
  report.gpu = gpu::GpuTimings{};
  report.gpu->chunks = 48;
  report.gpu->rest_uploads = 1;
  report.gpu->rest_kept = 47;
  report.gpu->uniform_chunks = 40;
  report.gpu->texel_chunks = 5;
  report.gpu->upload = 0.25;
  object = nlohmann::json::parse(summary_json(summary, report));
  EXPECT_EQ(object["gpu"]["chunks"], 48);
  EXPECT_EQ(object["gpu"]["rest_uploads"], 1);
  EXPECT_EQ(object["gpu"]["rest_kept"], 47);
  EXPECT_EQ(object["gpu"]["uniform_chunks"], 40);
  EXPECT_EQ(object["gpu"]["storage_chunks"], 3);  // neither the uniform block nor texels
  EXPECT_EQ(object["gpu"]["texel_chunks"], 5);
  EXPECT_EQ(object["gpu"]["upload_seconds"], 0.25);
  EXPECT_TRUE(object["gpu"].contains("dispatch_seconds") && object["gpu"].contains("download_seconds"));
}

TEST(WarningLog, PassesEverythingOnAndKeepsTheWarnings) {
  std::ostringstream target;
  WarningLog log(target);
  log << "probedeform: note: something\n";
  log << "probedeform: warning: "
      << "a.ply: " << 3 << " points left\n";
  log << "\rframe 1 [###]" << std::flush << "\r\033[K";
  log << "probedeform: warning: b.ply: another\n";
  log << "not probedeform: warning: inside a line\n";
  EXPECT_EQ(target.str(),
            "probedeform: note: something\nprobedeform: warning: a.ply: 3 points left\n\rframe 1 [###]\r\033[K"
            "probedeform: warning: b.ply: another\nnot probedeform: warning: inside a line\n");
  EXPECT_EQ(log.warnings(), (std::vector<std::string>{"a.ply: 3 points left", "b.ply: another"}));
}

TEST(WarningLog, KeepsTheWarningsOfADiscardingTarget) {
  std::ostream silent(nullptr);
  WarningLog log(silent);
  log << "probedeform: warning: kept\n";
  EXPECT_TRUE(log.good());
  EXPECT_EQ(log.warnings(), std::vector<std::string>{"kept"});
}

}  // namespace
}  // namespace probedeform
