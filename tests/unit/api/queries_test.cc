// api::ParseQueries: what `oldexctl classify` and the web console read to classify.
#include "common/api/queries.h"

#include <gtest/gtest.h>

#include <cmath>

namespace oldex::api {
namespace {

TEST(ParseQueries, CsvColumnsBecomeJointsAndFramesWithMissingCellsListed) {
  const auto q = ParseQueries(
      "theta2_01,theta2_02,theta3_01,theta3_02,behavior\r\n"
      "10,11,20,?,waving\n"
      "\n"
      "12,,22,23,cheer\n",
      "upload");
  ASSERT_TRUE(q.ok()) << q.status();
  ASSERT_EQ(q->size(), 2u);
  const Query& first = (*q)[0];
  EXPECT_EQ(first.where, "upload:2");
  EXPECT_EQ(first.expected, "waving");
  ASSERT_EQ(first.sequence.joint_names_size(), 2);
  EXPECT_EQ(first.sequence.joint_names(0), "theta2");
  EXPECT_EQ(first.sequence.joint_names(1), "theta3");
  ASSERT_EQ(first.sequence.frames_size(), 2);
  EXPECT_EQ(first.sequence.frames(0).positions_deg(0), 10);
  EXPECT_EQ(first.sequence.frames(0).positions_deg(1), 20);
  EXPECT_EQ(first.sequence.frames(1).positions_deg(0), 11);
  ASSERT_EQ(first.sequence.frames(1).missing_joints_size(), 1);  // theta3_02 = ?
  EXPECT_EQ(first.sequence.frames(1).missing_joints(0), 1u);
  EXPECT_EQ(first.sequence.label(), "");  // the label is the expectation, not sent
  EXPECT_EQ((*q)[1].where, "upload:4");   // lines as the user counts them, blank ones too
  EXPECT_EQ((*q)[1].sequence.frames(1).missing_joints(0), 0u);
}

TEST(ParseQueries, JsonOneSequenceOrOnePerLine) {
  const auto one = ParseQueries(R"({"jointNames": ["a"], "frames": [{"positionsDeg": [1]}],
                                    "label": "x"})",
                                "q.json");
  ASSERT_TRUE(one.ok()) << one.status();
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ((*one)[0].expected, "x");
  EXPECT_EQ((*one)[0].sequence.label(), "");
  const auto lines = ParseQueries(
      "{\"joint_names\": [\"a\"], \"frames\": [{\"positions_deg\": [1]}]}\n\n"
      "{\"joint_names\": [\"a\"], \"frames\": [{\"positions_deg\": [2]}], \"label\": \"y\"}\n",
      "upload");
  ASSERT_TRUE(lines.ok()) << lines.status();
  ASSERT_EQ(lines->size(), 2u);
  EXPECT_EQ((*lines)[1].where, "upload:3");
  EXPECT_EQ((*lines)[1].expected, "y");
}

TEST(ParseQueries, ErrorsSayWhereAndWhat) {
  auto bad = ParseQueries("{\"joint_names\": [\"a\"]}\n{nope}\n", "upload");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("upload:2: not an oldex.v1.JointSequence in JSON"),
            std::string::npos)
      << bad.status();
  bad = ParseQueries("x,y\n1,2\n", "f.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("f.csv: no <joint>_<NN> columns"), std::string::npos);
  bad = ParseQueries("theta2_01\n", "f.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("a header but no rows"), std::string::npos);
  bad = ParseQueries("theta2_01\nten\n", "f.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("f.csv:2:1"), std::string::npos) << bad.status();
  bad = ParseQueries("", "f.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("f.csv: the file is empty"), std::string::npos);
}

}  // namespace
}  // namespace oldex::api
