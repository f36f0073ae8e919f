#include "robotd/camera/frame_source.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace oldex::robotd {
namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CaptureSource: an OpenCV VideoCapture (device or file).
class CaptureSource final : public FrameSource {
 public:
  CaptureSource(cv::VideoCapture capture, std::string spec, bool live, SourceOptions options)
      : capture_(std::move(capture)), spec_(std::move(spec)), live_(live), options_(options) {}

  std::optional<TimedFrame> Next() override {
    for (int failures = 0; failures < (live_ ? options_.max_consecutive_failures : 1);) {
      TimedFrame f;
      if (capture_.read(f.image) && !f.image.empty()) {
        if (live_) {
          f.t = SteadySeconds();
        } else {
          const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
          f.t = ms > 0 ? ms / 1000.0 : static_cast<double>(index_) / options_.fps;
        }
        ++index_;
        if (f.image.channels() == 1) cv::cvtColor(f.image, f.image, cv::COLOR_GRAY2BGR);
        return f;
      }
      if (!live_) break;
      ++failures;
      ++unreadable_;
      spdlog::warn("{}: frame unreadable ({} in all)", spec_, unreadable_);
    }
    return std::nullopt;
  }
  std::uint64_t unreadable() const override { return unreadable_; }
  std::string describe() const override { return spec_; }
  bool live() const override { return live_; }

 private:
  cv::VideoCapture capture_;
  std::string spec_;
  bool live_;
  SourceOptions options_;
  std::uint64_t index_ = 0, unreadable_ = 0;
};

// PatternSource: numbered image files, read one by one so that a bad file is skipped rather
// than ending the sequence.
class PatternSource final : public FrameSource {
 public:
  PatternSource(std::string pattern, int first, SourceOptions options)
      : pattern_(std::move(pattern)), next_(first), options_(options) {}

  std::optional<TimedFrame> Next() override {
    for (;;) {
      const std::string path = Path(next_);
      if (!std::filesystem::exists(path)) return std::nullopt;
      const int index = next_++;
      TimedFrame f{cv::imread(path, cv::IMREAD_COLOR), index / options_.fps};
      if (!f.image.empty()) return f;
      ++unreadable_;
      spdlog::warn("{}: unreadable image, skipped ({} in all)", path, unreadable_);
    }
  }
  std::uint64_t unreadable() const override { return unreadable_; }
  std::string describe() const override { return pattern_; }
  std::string Path(int i) const {
    char buf[4096];
    std::snprintf(buf, sizeof buf, pattern_.c_str(), i);
    return buf;
  }

 private:
  std::string pattern_;
  int next_;
  SourceOptions options_;
  std::uint64_t unreadable_ = 0;
};

class StageRenderer final : public FrameSource {
 public:
  StageRenderer(behavior::JointSequence stage, double fps, sim::RenderOptions render)
      : stage_(std::move(stage)), fps_(fps), render_(std::move(render)) {}

  std::optional<TimedFrame> Next() override {
    const std::size_t frames = stage_.angles.empty() ? 0 : stage_.angles.front().size();
    if (next_ >= frames) return std::nullopt;
    const std::size_t f = next_++;
    auto angle = [&](const char* joint) {
      for (std::size_t j = 0; j < stage_.joints.size(); ++j) {
        if (stage_.joints[j] == joint) return stage_.angles[j][f];
      }
      return std::nan("");
    };
    const double t2 = angle("theta2"), t3 = angle("theta3");
    sim::RenderOptions o = render_;
    o.seed = render_.seed * 1000003 + f;
    if (std::isnan(t3)) o.hidden.insert("right_hand");
    if (std::isnan(t2)) o.hidden.insert({"right_elbow", "right_hand"});
    sim::Pose pose;
    pose.right = {std::isnan(t2) ? 0 : t2, std::isnan(t3) ? 180 : t3};
    return TimedFrame{sim::VirtualRobot(o).Render(pose).image, static_cast<double>(f) / fps_};
  }
  std::uint64_t unreadable() const override { return 0; }
  std::string describe() const override { return "virtual stage"; }

 private:
  behavior::JointSequence stage_;
  double fps_;
  sim::RenderOptions render_;
  std::size_t next_ = 0;
};

}  // namespace

absl::StatusOr<std::unique_ptr<FrameSource>> OpenFrameSource(const std::string& spec,
                                                             const SourceOptions& options) {
  if (spec.empty()) return absl::InvalidArgumentError("camera: empty source");
  if (absl::StrContains(spec, '%')) {
    // An image sequence: the first index that exists among 0 and 1.
    for (int first : {0, 1}) {
      auto p = std::make_unique<PatternSource>(spec, first, options);
      if (std::filesystem::exists(p->Path(first))) return p;
    }
    return absl::UnavailableError(
        absl::StrCat("camera '", spec, "': no image for index 0 or 1 of the pattern"));
  }
  cv::VideoCapture capture;
  bool live = true;
  int index = 0;
  if (absl::StartsWith(spec, "firewire:")) {
    if (!absl::SimpleAtoi(spec.substr(9), &index)) {
      return absl::InvalidArgumentError(absl::StrCat("camera '", spec, "': firewire:N"));
    }
    capture.open(index, cv::CAP_FIREWIRE);
  } else if (absl::SimpleAtoi(spec, &index)) {
    capture.open(index, cv::CAP_V4L2);
  } else if (absl::StartsWith(spec, "/dev/")) {
    capture.open(spec, cv::CAP_V4L2);
  } else {
    if (!std::filesystem::exists(spec)) {
      return absl::UnavailableError(absl::StrCat("camera '", spec, "': no such file"));
    }
    live = false;
    capture.open(spec);
  }
  if (!capture.isOpened()) {
    return absl::UnavailableError(absl::StrCat("camera '", spec, "' cannot be opened",
                                               live ? " (is it connected, and may this user "
                                                      "read it? see the video group)"
                                                    : " (not a video OpenCV can decode)"));
  }
  return std::make_unique<CaptureSource>(std::move(capture), spec, live, options);
}

std::unique_ptr<FrameSource> StageSource(behavior::JointSequence stage, double fps,
                                         sim::RenderOptions render) {
  return std::make_unique<StageRenderer>(std::move(stage), fps, std::move(render));
}

}  // namespace oldex::robotd
