// Set-up progress reports (trackmpc/core/progress.hpp, issue 16 "Progress").
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "trackmpc/core/progress.hpp"

using namespace trackmpc;

TEST(Progress, NothingReachesAnyoneWithoutAScope) {
  EXPECT_FALSE(progress_enabled());
  const ProgressStage stage("no listener");
  report_progress("ignored");  // must not crash
  EXPECT_FALSE(progress_enabled());
}

TEST(Progress, StagesNestAndAreJoined) {
  std::vector<std::string> lines;
  {
    const ProgressScope scope([&](const std::string& l) { lines.push_back(l); }, 0.0);
    EXPECT_TRUE(progress_enabled());
    const ProgressStage outer("MPC for tracking (N = 3)");
    {
      const ProgressStage inner("Gamma");
      report_progress("iteration 2");
    }
    report_progress("after");
  }
  EXPECT_FALSE(progress_enabled());
  const std::vector<std::string> want = {
      "MPC for tracking (N = 3)", "MPC for tracking (N = 3) / Gamma",
      "MPC for tracking (N = 3) / Gamma: iteration 2", "MPC for tracking (N = 3): after"};
  EXPECT_EQ(lines, want);
}

TEST(Progress, DetailsAreThrottledButStagesAreNot) {
  std::vector<std::string> lines;
  const ProgressScope scope([&](const std::string& l) { lines.push_back(l); }, 3600.0);
  const ProgressStage a("a");
  for (int k = 0; k < 1000; ++k) report_progress("step " + std::to_string(k));
  const ProgressStage b("b");
  const std::vector<std::string> want = {"a", "a / b"};
  EXPECT_EQ(lines, want);  // within the hour, no detail after the stage's first line
}

TEST(Progress, ScopesNestAndRestoreTheOuterReporter) {
  std::vector<std::string> outer_lines, inner_lines;
  const ProgressScope outer([&](const std::string& l) { outer_lines.push_back(l); }, 0.0);
  {
    const ProgressScope inner([&](const std::string& l) { inner_lines.push_back(l); }, 0.0);
    report_progress("to the inner");
  }
  report_progress("to the outer");
  EXPECT_EQ(inner_lines, std::vector<std::string>{"to the inner"});
  EXPECT_EQ(outer_lines, std::vector<std::string>{"to the outer"});
}

TEST(Progress, AReporterMayCancelByThrowing) {
  const ProgressScope scope([](const std::string&) { throw std::runtime_error("cancelled"); }, 0.0);
  EXPECT_THROW(report_progress("x"), std::runtime_error);
}

TEST(Progress, AStageWhoseBeginIsCancelledLeavesNoStageBehind) {
  std::vector<std::string> lines;
  bool cancel = true;
  const ProgressScope scope(
      [&](const std::string& l) {
        if (cancel) throw std::runtime_error("cancelled");
        lines.push_back(l);
      },
      0.0);
  EXPECT_THROW(ProgressStage("cancelled stage"), std::runtime_error);
  cancel = false;
  report_progress("after");
  EXPECT_EQ(lines, std::vector<std::string>{"after"});  // not "cancelled stage: after"
}
