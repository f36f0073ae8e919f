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
  // oldexctl's text trees name the order of the counts first, then ITI 3.10's format exactly.
  const std::string expected = "classes: c0 c1 c2 c3 c4 c5 c6 c7 c8\n" +
                               ReadFile(ReferencePath("iti-golden/synth300/expected_tree.txt"));
  CliRun r = Oldexctl("iti " + train + " --tree-out " + (dir_ / "b.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir_ / "b.txt"), expected);
  r = Oldexctl("iti " + train + " --incremental --shuffle 9 --chunk 7 --tree-out " +
               (dir_ / "i.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir_ / "i.txt"), expected);
  EXPECT_NE(r.out.find("transpositions"), std::string::npos) << r.out;
}

TEST_F(OldexctlIti, PruneClassifiesWithTheViewAndWritesTheFullTreeMarked) {
  const std::string train = ReferencePath("iti-golden/synth300/train.data");
  const CliRun r = Oldexctl("iti " + train + " --prune --test " +
                            ReferencePath("iti-golden/synth300/test.data") + " --tree-out " +
                            (dir_ / "p.txt").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("tree: 50 tests, 51 leaves, depth 12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pruned view: 20 tests, 21 leaves, depth 11"), std::string::npos) << r.out;
  // The view's accuracy, not the full tree's 79.50% (159 of 200).
  EXPECT_NE(r.out.find("accuracy: 78.50% (157 of 200)"), std::string::npos) << r.out;
  // The written tree is ITI 3.10's, whole, with the view's stopping points marked.
  std::string written = ReadFile(dir_ / "p.txt");
  std::size_t marks = 0;
  for (std::size_t at; (at = written.find("] pruned\n")) != std::string::npos; ++marks) {
    written.replace(at, 9, "]\n");
  }
  EXPECT_EQ(marks, 14u);
  EXPECT_EQ(written, "classes: c0 c1 c2 c3 c4 c5 c6 c7 c8\n" +
                         ReadFile(ReferencePath("iti-golden/synth300/expected_tree.txt")));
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
  EXPECT_EQ(r.exit_code, 2);  // input that cannot be parsed
  EXPECT_NE(r.out.find("bad.data:2:3: expected a number for 'y', got 'oops'"), std::string::npos)
      << r.out;
  const fs::path short_row = Write("short.data", "1,2,yes\n3,no\n");
  r = Oldexctl("iti " + short_row.string() + " --names " + names.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("short.data:2:1: expected 3 values, found 2"), std::string::npos) << r.out;
  const fs::path unknown = Write("u.data", "1,2,maybe\n");
  r = Oldexctl("iti " + unknown.string() + " --names " + names.string());
  EXPECT_NE(r.out.find("u.data:1:5: unknown class 'maybe'"), std::string::npos) << r.out;
}

TEST_F(OldexctlIti, UsageErrorsExitTwoWithHelpfulText) {
  CliRun r = Oldexctl("iti " + ReferencePath("iti-golden/pima/pima.data") + " --chunk 5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("go with --incremental"), std::string::npos) << r.out;
  for (const char* chunk : {"0", "-5"}) {  // not wrapped round to 2^64 - 5
    r = Oldexctl("iti " + ReferencePath("iti-golden/pima/pima.data") + " --incremental --chunk " +
                 chunk);
    EXPECT_EQ(r.exit_code, 2) << chunk;
    EXPECT_NE(r.out.find("--chunk"), std::string::npos) << r.out;
  }
  r = Oldexctl("iti /no/such/file.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find("File does not exist"), std::string::npos) << r.out;
  r = Oldexctl("iti --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--incremental"), std::string::npos);
  EXPECT_NE(r.out.find("Examples:"), std::string::npos);
}

// Data at the edges of what a file can hold: values near the largest double get a tree (their
// difference overflowed into a cut at infinity, and the tree grew until the stack overflowed);
// text that is not UTF-8 is an error where it is (it aborted the JSON output); a test file
// with no rows is an error, not an accuracy of 0 of 0.
TEST_F(OldexctlIti, ExtremeValuesOtherEncodingsAndEmptyTestsGetATreeOrAClearError) {
  const fs::path huge = Write("huge.csv", "a,class\n-1e308,x\n1e308,y\n-1e308,x\n");
  CliRun r = Oldexctl("iti " + huge.string() + " --incremental --tree-out - --format json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("\"cut\": 0.0"), std::string::npos) << r.out;

  const fs::path latin1 = Write("latin1.csv", "a,colour,class\n1,caf\xe9,x\n2,th\xe9,y\n");
  r = Oldexctl("iti " + latin1.string() + " --tree-out - --format json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("latin1.csv:2:6: byte 0xe9 is not UTF-8 text"), std::string::npos) << r.out;
  const fs::path utf8 = Write("utf8.csv", "a,colour,class\n1,caf\xc3\xa9,x\n1,th\xc3\xa9,y\n");
  r = Oldexctl("iti " + utf8.string() + " --tree-out - --format json");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("caf\xc3\xa9"), std::string::npos) << r.out;

  const fs::path train =
      Write("t.arff", "@relation r\n@attribute x numeric\n@attribute c {a,b}\n@data\n1,a\n2,b\n");
  const fs::path empty =
      Write("e.arff", "@relation r\n@attribute x numeric\n@attribute c {a,b}\n@data\n");
  r = Oldexctl("iti " + train.string() + " --test " + empty.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("e.arff: no instances"), std::string::npos) << r.out;
}

// Labels that alternate along a column make ITI's tree a chain, one level per row: 20,000 rows
// crashed oldexctl (exit 139).  The depth limit stops it and says so, --quiet or not.
TEST_F(OldexctlIti, AChainStopsAtTheDepthLimitWhichSaysSo) {
  std::string rows = "a,class\n";
  for (int i = 0; i < 20000; ++i) rows += std::to_string(i) + (i % 2 ? ",y\n" : ",x\n");
  const std::string chain = Write("chain.csv", rows).string();
  CliRun r = Oldexctl("iti " + chain);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("tree: 100 tests, 101 leaves, depth 100"), std::string::npos) << r.out;
  const std::string said =
      "the tree reached the depth limit (--max-depth 100): 1 leaf at depth 100 holds more than "
      "one class, which ITI without the limit may split further";
  EXPECT_NE(r.out.find(said), std::string::npos) << r.out;
  r = Oldexctl("iti " + chain + " --max-depth 7 --incremental --chunk 5000 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("--max-depth 7): 1 leaf at depth 7 holds"), std::string::npos) << r.out;
  // Where the limit does not bind, nothing is said.
  r = Oldexctl("iti " + ReferencePath("iti-golden/synth300/train.data") + " --max-depth 12");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.find("depth limit"), std::string::npos) << r.out;
  for (const char* bad : {"0", "1001", "-3", "x"}) {
    r = Oldexctl("iti " + chain + " --max-depth " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find("--max-depth"), std::string::npos) << r.out;
  }
}

// One typo in a numeric column is an error at its cell, whether the file is the training or
// the test data; the user may declare the column's kind instead.
TEST_F(OldexctlIti, AStrayTokenInANumericColumnIsAnErrorNotANewKind) {
  std::string rows = "outlook,temperature,play\n";
  for (int i = 0; i < 12; ++i) {
    rows += std::string(i % 3 ? "sunny," : "rain,") + std::to_string(60 + i) +
            (60 + i < 66 ? ",yes\n" : ",no\n");
  }
  const std::string good = Write("weather.csv", rows).string();
  rows.insert(rows.find("68"), "hot");
  rows.erase(rows.find("hot") + 3, 2);  // line 10: "sunny,hot,no" (the 68 became 'hot')
  const std::string typo = Write("badnum.csv", rows).string();
  CliRun r = Oldexctl("iti " + typo);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(typo + ":10:7: column 'temperature' has 11 numbers and 1 other values"),
            std::string::npos)
      << r.out;
  r = Oldexctl("iti " + good + " --test " + typo);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(typo + ":10:7: expected a number for 'temperature', got 'hot'"),
            std::string::npos)
      << r.out;
  r = Oldexctl("iti " + typo + " --numeric temperature");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(typo + ":10:7: expected a number for 'temperature', got 'hot'"),
            std::string::npos)
      << r.out;
  // The class follows the temperature (warm days: no): numeric, the tree cuts it; declared
  // symbolic, it tests values.
  r = Oldexctl("iti " + good + " --tree-out -");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("temperature < "), std::string::npos) << r.out;
  r = Oldexctl("iti " + typo + " --symbolic temperature --tree-out -");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("temperature = "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("temperature < "), std::string::npos) << r.out;
  EXPECT_EQ(Oldexctl("iti " + ReferencePath("iti-golden/pima/pima.data") + " --numeric glucose")
                .exit_code,
            2)
      << "C4.5 states its kinds";
}

// One exit-code table for every subcommand: printed by each --help, and the same failure exits
// the same way in each command (2: a missing column, a malformed file, a header without rows).
TEST_F(OldexctlIti, EveryCommandHasTheOneExitCodeTable) {
  for (const char* cmd :
       {"",           "iti",         "replay",     "simulate",     "stream", "experiment",
        "sessions",   "create",      "session",    "contexts",     "tree",   "diff",
        "events",     "export",      "import",     "delete",       "robots", "classify",
        "chain",      "chain start", "chain stop", "chain status", "token",  "token create",
        "token list", "token revoke"}) {
    const CliRun r = Oldexctl(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd << ": " << r.out;
    // Exactly once: each command's own (a subcommand does not inherit the top level's).
    const std::size_t at = r.out.find("Exit codes: 0 done; 1 refused");
    EXPECT_NE(at, std::string::npos) << cmd;
    EXPECT_EQ(r.out.find("Exit codes:", at + 1), std::string::npos) << cmd;
  }
  // The server flags are the top level's to explain; a file command's help does not.
  EXPECT_EQ(Oldexctl("iti --help").out.find("OLDEX_SERVER"), std::string::npos);
  const std::string csv = Write("s.csv", "t,x,c\n1,1,a\n1,2,b\n").string();
  EXPECT_EQ(Oldexctl("iti " + csv + " --class nosuch").exit_code, 2);
  EXPECT_EQ(Oldexctl("replay " + csv + " --iteration t --label nosuch").exit_code, 2);
  const std::string malformed = Write("m.csv", "t,x,c\n1,'2,a\n").string();
  EXPECT_EQ(Oldexctl("iti " + malformed).exit_code, 2);
  EXPECT_EQ(Oldexctl("replay " + malformed + " --iteration t --label c").exit_code, 2);
  const std::string header = Write("h.csv", "t,x,c\n").string();
  CliRun r = Oldexctl("iti " + header);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("a header but no rows"), std::string::npos) << r.out;
  EXPECT_EQ(Oldexctl("replay " + header + " --iteration t --label c").exit_code, 2);
  EXPECT_EQ(Oldexctl("simulate --behaviors dance").exit_code, 2);
  EXPECT_EQ(Oldexctl("stream stagger --concepts X").exit_code, 2);
  EXPECT_EQ(
      Oldexctl("iti " + csv + " --tree-out " + (dir_ / "no/such/dir/t.txt").string()).exit_code, 2);
}

}  // namespace
