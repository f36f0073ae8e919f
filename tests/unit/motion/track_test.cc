// Repair (paper §5.1) and resampling to F frames (§4.1).
#include "robotd/motion/track.h"

#include <gtest/gtest.h>

namespace oldex::robotd {
namespace {

TEST(Repair, InterpolatesMissingSamplesAndCountsThem) {
  Track t{{0, 1, 2, 3}, {10.0, std::nullopt, std::nullopt, 40.0}};
  const RepairStats s = Repair(t, {.max_speed_deg_s = 100});
  EXPECT_EQ(s.indeterminable, 2);
  EXPECT_EQ(s.too_fast, 0);
  EXPECT_DOUBLE_EQ(*t.angle[1], 20);
  EXPECT_DOUBLE_EQ(*t.angle[2], 30);
}

TEST(Repair, ReplacesAnImpossibleJumpByItsNeighbours) {
  // 40° in 0.04 s is 1,000°/s: beyond the joint, so the 80 is a bad capture.
  Track t{{0.00, 0.04, 0.08, 0.12}, {40.0, 80.0, 42.0, 43.0}};
  const RepairStats s = Repair(t, {.max_speed_deg_s = 600});
  EXPECT_EQ(s.too_fast, 1);
  EXPECT_DOUBLE_EQ(*t.angle[1], 41);
  EXPECT_DOUBLE_EQ(*t.angle[2], 42);
}

TEST(Repair, CannotInventTheEndsOfATrack) {
  Track t{{0, 1, 2}, {std::nullopt, 5.0, std::nullopt}};
  const RepairStats s = Repair(t);
  EXPECT_EQ(s.unrepairable, 2);
  EXPECT_FALSE(t.angle[0].has_value());
  EXPECT_FALSE(t.angle[2].has_value());
}

TEST(Resample, GivesExactlyFFramesBetweenStartAndStop) {
  // 0° at t = 0 rising to 140° at t = 1.4 s, sampled unevenly.
  Track t{{0.0, 0.3, 0.35, 1.0, 1.4}, {0.0, 30.0, 35.0, 100.0, 140.0}};
  const auto f = Resample(t, 0.0, 1.4, 15);
  ASSERT_EQ(f.size(), 15u);
  for (int i = 0; i < 15; ++i) EXPECT_NEAR(f[static_cast<std::size_t>(i)], 10.0 * i, 1e-9);
  // Outside the samples: the nearest value.
  const auto wide = Resample(t, -1, 2, 3);
  EXPECT_DOUBLE_EQ(wide[0], 0);
  EXPECT_DOUBLE_EQ(wide[2], 140);
  EXPECT_TRUE(Resample(Track{{0}, {std::nullopt}}, 0, 1, 15).empty());
}

TEST(Segments, ArmUpDownAndStill) {
  EXPECT_EQ(Segments({0, 10, 20, 21, 10}), (std::vector<int>{0, 1, 1, 0, -1}));
}

}  // namespace
}  // namespace oldex::robotd
