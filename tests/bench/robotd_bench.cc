// robotd's camera-to-sequence path, timed (issue: end-to-end camera-to-sequence latency).
//
//   BM_FrameToAngles   one frame as a camera delivers it — decoded from an MJPG video through
//                      OpenCV (camera/frame_source.h) — to the arm's angles (detect + kinematics):
//                      the work done per frame while the teacher performs.
//   BM_FinishSequence  at the stop time: repair, resampling to 15 frames and the API message —
//                      the latency from the last frame to the sequence being ready to send.
//   BM_StageObservation a virtual robot's whole observation: 15 stage frames rendered, detected
//                      and turned into a sequence (what `oldex-robotd run --virtual` does).
//
//   build/tests/bench/robotd_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "common/api/sequence_proto.h"
#include "common/behavior/catalog.h"
#include "robotd/camera/frame_source.h"
#include "robotd/motion/sequencer.h"

namespace {

using namespace oldex;

// A 2-second 30 fps MJPG clip of the virtual robot waving, with sensor noise.
std::string Clip() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() /
                           ("oldex_bench_" + std::to_string(::getpid()) + ".avi"))
                              .string();
    cv::VideoWriter w(p, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, {640, 480});
    const auto& b = behavior::PaperBehaviors()[0];
    for (int i = 0; i < 60; ++i) {
      const sim::VirtualRobot robot(
          {.noise_sigma = 4, .blur = 3, .seed = static_cast<unsigned>(i)});
      w.write(robot.Render({{}, {b.theta2[i % 15], b.theta3[i % 15]}}).image);
    }
    return p;
  }();
  return path;
}

void BM_FrameToAngles(benchmark::State& state) {
  const robotd::LandmarkDetector detector(robotd::PaperLandmarks(640, 480));
  robotd::Sequencer seq(detector);
  auto source = *robotd::OpenFrameSource(Clip());
  for (auto _ : state) {
    auto f = source->Next();
    if (!f) {
      state.PauseTiming();
      source = *robotd::OpenFrameSource(Clip());
      f = source->Next();
      state.ResumeTiming();
    }
    seq.Add(f->t, f->image);
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrameToAngles)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_FinishSequence(benchmark::State& state) {
  const robotd::LandmarkDetector detector(robotd::PaperLandmarks(640, 480));
  robotd::Sequencer seq(detector);
  auto source = *robotd::OpenFrameSource(Clip());
  double last = 0;
  while (auto f = source->Next()) {  // a 2 s performance at 30 fps
    seq.Add(f->t, f->image);
    last = f->t;
  }
  for (auto _ : state) {
    auto r = seq.Finish(0, last, 15);
    benchmark::DoNotOptimize(api::ToProto(r->sequence));
  }
}
BENCHMARK(BM_FinishSequence)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_StageObservation(benchmark::State& state) {
  const robotd::LandmarkDetector detector(robotd::PaperLandmarks(640, 480));
  const auto& b = behavior::PaperBehaviors()[0];
  behavior::JointSequence stage;
  stage.joints = {"theta2", "theta3"};
  stage.angles = {b.theta2, b.theta3};
  for (auto _ : state) {
    robotd::Sequencer seq(detector);
    auto source = robotd::StageSource(stage, 5, {.noise_sigma = 2, .blur = 3});
    while (auto f = source->Next()) seq.Add(f->t, f->image);
    benchmark::DoNotOptimize(seq.Finish(0, 14 / 5.0, 15));
  }
}
BENCHMARK(BM_StageObservation)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
