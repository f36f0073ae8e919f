// `oldexctl experiment paper` writes its report, data and real gnuplot plots.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"

namespace {

using OldexctlExperiment = oldex::testing::ScratchDir;

using oldex::testing::ReadFile;

TEST_F(OldexctlExperiment, PaperWritesReportDataAndPlots) {
  const auto out = dir_ / "paper";
  const auto r = oldex::testing::RunCommand(
      std::string(OLDEXCTL) + " experiment paper --seeds 3 --out " + out.string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string report = ReadFile(out / "report.md");
  for (const char* section : {"## ITI trained on all repetitions", "## Out-of-context accuracy",
                              "## Where OLDEX places the drift delimiter", "## SLICE-1 baseline",
                              "## Not reproduced yet"}) {
    EXPECT_NE(report.find(section), std::string::npos) << section;
  }
  // 20 repetitions, 9 points of Fig. 10, 3 seeds.
  auto rows = [&](const char* f) {
    const std::string t = ReadFile(out / f);
    return std::count(t.begin(), t.end(), '\n') - 1;
  };
  EXPECT_EQ(rows("accuracy_by_repetition.csv"), 20);
  EXPECT_EQ(rows("fig10.csv"), 9);
  EXPECT_EQ(rows("delimiters.csv"), 3);
  EXPECT_EQ(rows("slice1.csv"), 3);
  for (const char* svg : {"fig10.svg", "delimiters.svg"}) {
    const std::string s = ReadFile(out / svg);
    EXPECT_NE(s.find("<svg"), std::string::npos) << svg;
    EXPECT_GT(s.size(), 2000u) << svg;  // axes, curves and labels, not an empty page
  }
  EXPECT_NE(ReadFile(out / "fig10.svg").find("out-of-context"), std::string::npos);
}

TEST_F(OldexctlExperiment, UnknownExperimentIsAUsageError) {
  const auto r = oldex::testing::RunCommand(std::string(OLDEXCTL) + " experiment nonsense --out " +
                                            dir_.string() + " 2>&1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find("nonsense"), std::string::npos) << r.out;
}

}  // namespace
