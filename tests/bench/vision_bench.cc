// Landmark detection speed at 640×480 with the twelve stickers (issue: ≥ 2,000 frames/s per
// core).  BM_Detect is robotd's detector (lookup table, quiet blocks skipped, one pass, trim);
// BM_DetectBusy the same on a frame of random colours (nothing to skip); BM_Baseline is the
// straightforward way — cvtColor to HSV, then inRange + moments per landmark, no trim — for
// comparison.  Frames come from the virtual robot with noise, so pixel values vary.
//
//   build/tests/bench/vision_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "common/sim/virtual_robot.h"
#include "robotd/vision/landmarks.h"

namespace {

cv::Mat Frame() {
  oldex::sim::VirtualRobot robot({.noise_sigma = 6, .blur = 3});
  return robot.Render({{40, 140}, {90, 160}}).image;
}

// Arg: the detector's coarse_step (1 = the paper's rule, the default).
void BM_Detect(benchmark::State& state) {
  const cv::Mat frame = Frame();
  const oldex::robotd::LandmarkDetector detector(oldex::robotd::PaperLandmarks(640, 480),
                                                 {.coarse_step = static_cast<int>(state.range(0))});
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(frame));
  state.SetItemsProcessed(state.iterations());
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Detect)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// A pathological frame: every pixel a random colour, so no block is quiet and a large share of
// the pixels match some sticker's colour (each match is accumulated for its landmarks).
void BM_DetectBusy(benchmark::State& state) {
  cv::Mat frame(480, 640, CV_8UC3);
  cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(256));
  const oldex::robotd::LandmarkDetector detector(oldex::robotd::PaperLandmarks(640, 480));
  for (auto _ : state) benchmark::DoNotOptimize(detector.Detect(frame));
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DetectBusy)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_Baseline(benchmark::State& state) {
  const cv::Mat frame = Frame();
  const auto specs = oldex::robotd::PaperLandmarks(640, 480);
  cv::Mat hsv, mask;
  for (auto _ : state) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    for (const auto& s : specs) {
      cv::inRange(hsv(s.region), s.hsv_low, s.hsv_high, mask);
      benchmark::DoNotOptimize(cv::moments(mask, true));
    }
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Baseline)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
