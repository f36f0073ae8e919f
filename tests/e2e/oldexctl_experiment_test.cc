// `oldexctl experiment paper` writes its report, data and real gnuplot plots.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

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
  for (const char* section :
       {"## ITI trained on all repetitions", "## Out-of-context accuracy",
        "## Where OLDEX places the drift delimiter", "## SLICE-1 baseline", "## Table II",
        "## The trees of the two drift contexts", "## Sensitivity of the drift rule",
        "## Generality: STAGGER and SEA", "## Configuration changes and missing patience",
        "## OLDEX beside the classic detectors", "## The defaults, and why"}) {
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
  EXPECT_EQ(rows("table2.csv"), 3 * 2 * 3);         // scenarios × test sets × models
  EXPECT_EQ(rows("sensitivity.csv") % (2 * 4), 0);  // variants × behaviour sets × drift scales
  EXPECT_GE(rows("sensitivity.csv"), 2 * 2 * 4);
  EXPECT_EQ(rows("streams.csv") % 2, 0);  // STAGGER and SEA for each variant
  EXPECT_EQ(rows("study.csv"), 9 * 6);    // the study's streams × methods
  EXPECT_EQ(rows("study_plot.csv"), 9);   // one row per stream
  {
    // The plot's columns: the stream, then C-F1 and accuracy of each of the 6 methods.
    const std::string plot = ReadFile(out / "study_plot.csv");
    const std::string header = plot.substr(0, plot.find('\n'));
    EXPECT_EQ(std::count(header.begin(), header.end(), ','), 2 * 6) << header;
    EXPECT_NE(ReadFile(out / "study.gp").find("i=2:7"), std::string::npos);
    EXPECT_NE(ReadFile(out / "study.gp").find("i=8:13"), std::string::npos);
  }
  // The study's elbow loss: OLDEX's configuration rule finds it in every seed, at once.
  EXPECT_NE(ReadFile(out / "study.csv").find("elbow lost,OLDEX evidence,3,3,3,0,"),
            std::string::npos)
      << ReadFile(out / "study.csv");
  // Where the drift delimiter lands under seeds 1-3 (the simulator and OLDEX are deterministic),
  // and the report says what the data say.
  EXPECT_EQ(ReadFile(out / "delimiters.csv"), "seed,first_delimiter_repetition\n1,6\n2,7\n3,7\n");
  EXPECT_NE(report.find("3 seeds: first delimiter at 6, 7, 7."), std::string::npos) << report;
  // The paper's Table II claim: on each test set, the model of the matching configuration is
  // the more accurate (one robot breaking: columns original/model 1 vs model 2 and
  // damaged/model 2 vs model 1).
  std::map<std::string, double> cell;
  {
    std::istringstream t(ReadFile(out / "table2.csv"));
    std::string line;
    std::getline(t, line);
    while (std::getline(t, line)) {
      std::vector<std::string> f;
      std::istringstream l(line);
      for (std::string x; std::getline(l, x, ',');) f.push_back(x);
      ASSERT_EQ(f.size(), 6u) << line;
      if (f[3] == "1") cell[f[0] + "/" + f[1] + "/" + f[2]] = std::stod(f[4]);
    }
  }
  EXPECT_GT(cell["1/original/1"], cell["1/original/2"]);
  EXPECT_GT(cell["1/damaged/2"], cell["1/damaged/1"]);
  EXPECT_FALSE(cell.count("0/original/2"));  // no damaged model when no robot breaks
  for (const char* svg : {"fig10.svg", "delimiters.svg", "sensitivity.svg", "fig11.svg",
                          "fig11_trigger.svg", "fig12.svg", "study.svg"}) {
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
