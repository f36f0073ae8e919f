// landmarks.h — coloured-sticker landmark detection (paper §3.2.1).
//
// Per landmark: an HSV colour range and an image region (arm stickers in the upper half, leg
// stickers in the lower).  Its centre is the mean of the matching pixels in the region,
// recomputed from only the matching pixels within ±trim pixels of that mean (outliers out);
// fewer than `min_pixels` matches and the landmark is missing in that frame.
//
// Speed: the colour test is a lookup table over 15-bit BGR (5 bits per channel, the HSV ranges
// evaluated once per table cell), and one coarse pass over the image accumulates every
// landmark's sums; the trim pass reads only each landmark's ±trim window, at full resolution.
// Blocks of 16 pixels too unsaturated for any colour (a SIMD test of neighbouring bytes' spread
// against the least spread of any matching table cell) are skipped without lookups; the result
// is the same as looking every pixel up.
//
//   LandmarkDetector d(PaperLandmarks(640, 480));
//   std::vector<std::optional<cv::Point2d>> centres = d.Detect(frame);
//
// Thread safety: Detect is const and may run concurrently.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace oldex::robotd {

struct LandmarkSpec {
  std::string name;
  cv::Scalar hsv_low, hsv_high;  // OpenCV HSV: H 0..180, S and V 0..255; H low > high wraps
  cv::Rect region;
};

// PaperLandmarks: the paper's twelve stickers (common/stickers) with the paper's regions.
std::vector<LandmarkSpec> PaperLandmarks(int width, int height);

struct DetectorOptions {
  int min_pixels = 12;
  double trim = 20;  // pixels either side of the first mean
  // The first mean is taken over every `coarse_step`-th row and column (1 = every pixel, the
  // paper's rule, the default).  The trimmed mean is always over every pixel of the ±trim
  // window, so clean stickers come out the same; 2 makes the scan ~3× faster
  // (tests/bench/vision_bench) but weighs a stray speck from fewer samples, which can pull the
  // first mean far enough to lose the sticker (LandmarkDetector tests show both).
  int coarse_step = 1;
};

class LandmarkDetector {
 public:
  explicit LandmarkDetector(std::vector<LandmarkSpec> specs, DetectorOptions options = {});

  // Detect returns one centre per spec, in the specs' order (nullopt = missing).  `frame` is
  // CV_8UC3 BGR.
  std::vector<std::optional<cv::Point2d>> Detect(const cv::Mat& frame) const;
  const std::vector<LandmarkSpec>& specs() const { return specs_; }

 private:
  std::vector<LandmarkSpec> specs_;
  DetectorOptions options_;
  // lut_[q] is a bit set of the colours (distinct HSV ranges) a quantised BGR value matches.
  std::vector<std::uint8_t> lut_;
  std::vector<int> colour_of_;  // spec -> colour bit
  // The least channel spread (max − min) of any BGR value that matches a colour: blocks of
  // pixels whose neighbouring bytes all differ by less are skipped without a lookup.
  int min_spread_ = 0;
};

}  // namespace oldex::robotd
