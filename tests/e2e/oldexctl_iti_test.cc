// `oldexctl iti` run as a user runs it: the real binary, real files, exit codes and output.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/unit/iti/testing.h"

namespace {

namespace fs = std::filesystem;
using oldex::iti::testing::ReferencePath;

using CliRun = oldex::testing::CommandResult;

CliRun Oldexctl(const std::string& args) {
  return oldex::testing::RunCommand(std::string(OLDEXCTL) + " " + args + " 2>&1");
}

using oldex::testing::ReadFile;

using OldexctlIti = oldex::testing::ScratchDir;

TEST_F(OldexctlIti, BatchAndIncrementalWriteItiThreeTenTree) {
  const std::string train = ReferencePath("iti-golden/synth300/train.data");
  const std::string expected = ReadFile(ReferencePath("iti-golden/synth300/expected_tree.txt"));
  CliRun r = Oldexctl("iti " + train + " --tree-out " + (dir_ / "b.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir_ / "b.txt"), expected);
  r = Oldexctl("iti " + train + " --incremental --shuffle 9 --chunk 7 --tree-out " +
               (dir_ / "i.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir_ / "i.txt"), expected);
  EXPECT_NE(r.out.find("transpositions"), std::string::npos) << r.out;
}

TEST_F(OldexctlIti, TestFilePrintsAccuracyAndConfusion) {
  const CliRun r = Oldexctl("iti " + ReferencePath("iti-golden/synth300/train.data") + " --test " +
                            ReferencePath("iti-golden/synth300/test.data"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("accuracy: 79.50% (159 of 200)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("confusion"), std::string::npos);
}

TEST_F(OldexctlIti, CsvWithNamedClassColumnAndPredictions) {
  const fs::path csv = Write("t.csv",
                             "colour,size,label,weight\n"
                             "red,1,small,?\nred,2,small,3\nblue,8,big,4\nblue,9,big,\n"
                             "red,7,big,5\ngreen,1,small,1\n");
  const CliRun r = Oldexctl("iti " + csv.string() + " --class label --predictions --tree-out -");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("6 instances, 3 attributes, 2 classes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("size < 4.5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("line,actual,predicted,probability"), std::string::npos);
  EXPECT_NE(r.out.find("2,small,small,1.0000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("accuracy: 100.00%"), std::string::npos);
}

TEST_F(OldexctlIti, ArffAndJsonAndDot) {
  const fs::path arff = Write("t.arff",
                              "% a comment\n@relation r\n@attribute x numeric\n"
                              "@attribute 'kind' {a,b}\n@attribute class {yes,no}\n@data\n"
                              "1,a,yes\n2,a,yes\n3,b,no\n4,b,no\n");
  CliRun r = Oldexctl("iti " + arff.string() + " --tree-out " + (dir_ / "t.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string json = ReadFile(dir_ / "t.json");
  EXPECT_NE(json.find("\"classes\": [\n    \"yes\",\n    \"no\"\n  ]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"attribute\": \"kind\""), std::string::npos) << json;
  r = Oldexctl("iti " + arff.string() + " --format dot --tree-out " + (dir_ / "t.gv").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir_ / "t.gv").rfind("digraph tree {", 0), 0u);
}

TEST_F(OldexctlIti, SvgIsDrawnByGraphviz) {
  const CliRun r = Oldexctl("iti " + ReferencePath("iti-golden/pima/pima.data") +
                            " -q --tree-out " + (dir_ / "pima.svg").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string svg = ReadFile(dir_ / "pima.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("glucose &lt; 127.5"), std::string::npos);
}

TEST_F(OldexctlIti, MalformedInputSaysFileLineAndColumn) {
  const fs::path names = Write("bad.names", "yes,no.\nx: continuous.\ny: continuous.\n");
  const fs::path data = Write("bad.data", "1,2,yes\n3,oops,no\n");
  CliRun r = Oldexctl("iti " + data.string() + " --names " + names.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("bad.data:2:3: expected a number for 'y', got 'oops'"), std::string::npos)
      << r.out;
  const fs::path short_row = Write("short.data", "1,2,yes\n3,no\n");
  r = Oldexctl("iti " + short_row.string() + " --names " + names.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("short.data:2:1: expected 3 values, found 2"), std::string::npos) << r.out;
  const fs::path unknown = Write("u.data", "1,2,maybe\n");
  r = Oldexctl("iti " + unknown.string() + " --names " + names.string());
  EXPECT_NE(r.out.find("u.data:1:5: unknown class 'maybe'"), std::string::npos) << r.out;
}

TEST_F(OldexctlIti, UsageErrorsExitTwoWithHelpfulText) {
  CliRun r = Oldexctl("iti " + ReferencePath("iti-golden/pima/pima.data") + " --chunk 5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("go with --incremental"), std::string::npos) << r.out;
  r = Oldexctl("iti /no/such/file.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find("File does not exist"), std::string::npos) << r.out;
  r = Oldexctl("iti --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--incremental"), std::string::npos);
  EXPECT_NE(r.out.find("Examples:"), std::string::npos);
}

}  // namespace
