#include "robotd/vision/landmarks.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "common/stickers/stickers.h"

namespace oldex::robotd {
namespace {

inline int Quantise(const std::uint8_t* bgr) {
  return (bgr[0] >> 3) | ((bgr[1] >> 3) << 5) | ((bgr[2] >> 3) << 10);
}

bool InRange(const cv::Vec3b& hsv, const cv::Scalar& lo, const cv::Scalar& hi) {
  const bool hue = lo[0] <= hi[0] ? (hsv[0] >= lo[0] && hsv[0] <= hi[0])
                                  : (hsv[0] >= lo[0] || hsv[0] <= hi[0]);  // wraps past 180
  return hue && hsv[1] >= lo[1] && hsv[1] <= hi[1] && hsv[2] >= lo[2] && hsv[2] <= hi[2];
}

}  // namespace

std::vector<LandmarkSpec> PaperLandmarks(int width, int height) {
  // Each sticker's hue centre ±10 (OpenCV hue = degrees / 2).
  std::vector<LandmarkSpec> out;
  const auto& names = stickers::LandmarkNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double h = stickers::ColourOf(i).hue;
    const cv::Scalar lo(h < 10 ? h + 170 : h - 10, 120, 100),
        hi(h + 10 > 180 ? h - 170 : h + 10, 255, 255);
    const bool arm = i < stickers::kArmLandmarks;
    out.push_back({names[i], lo, hi,
                   arm ? cv::Rect(0, 0, width, height / 2)
                       : cv::Rect(0, height / 2, width, height - height / 2)});
  }
  return out;
}

LandmarkDetector::LandmarkDetector(std::vector<LandmarkSpec> specs, DetectorOptions options)
    : specs_(std::move(specs)), options_(options), lut_(1 << 15, 0) {
  // Distinct colour ranges get one bit each (at most 8).
  std::vector<std::pair<cv::Scalar, cv::Scalar>> colours;
  for (const LandmarkSpec& s : specs_) {
    int bit = -1;
    for (std::size_t c = 0; c < colours.size(); ++c) {
      if (colours[c].first == s.hsv_low && colours[c].second == s.hsv_high)
        bit = static_cast<int>(c);
    }
    if (bit < 0) {
      CV_Assert(colours.size() < 8);
      bit = static_cast<int>(colours.size());
      colours.emplace_back(s.hsv_low, s.hsv_high);
    }
    colour_of_.push_back(bit);
  }
  // Every quantised BGR value (at its cell's centre) through HSV once.
  cv::Mat bgr(1, 1 << 15, CV_8UC3), hsv;
  for (int q = 0; q < (1 << 15); ++q) {
    bgr.at<cv::Vec3b>(0, q) = cv::Vec3b(static_cast<std::uint8_t>(((q & 31) << 3) | 4),
                                        static_cast<std::uint8_t>((((q >> 5) & 31) << 3) | 4),
                                        static_cast<std::uint8_t>((((q >> 10) & 31) << 3) | 4));
  }
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  int spread = 255;
  for (int q = 0; q < (1 << 15); ++q) {
    const cv::Vec3b v = hsv.at<cv::Vec3b>(0, q);
    for (std::size_t c = 0; c < colours.size(); ++c) {
      if (InRange(v, colours[c].first, colours[c].second))
        lut_[q] |= static_cast<std::uint8_t>(1 << c);
    }
    if (lut_[q]) {
      // The least (max − min) channel spread of any BGR value in this cell.
      const int b = q & 31, g = (q >> 5) & 31, r = (q >> 10) & 31;
      const int hi = std::max({b, g, r}), lo = std::min({b, g, r});
      spread = std::min(spread, std::max(0, 8 * (hi - lo) - 7));
    }
  }
  min_spread_ = spread;
}

namespace {

// QuietBlock: true when none of the 16 pixels at p (48 bytes, BGR) can match any colour: no
// two bytes one or two apart differ by min_spread or more.  Every pixel's max − min channel
// spread is such a difference, so a pixel that matches (spread >= min_spread, the least
// spread of any matching cell) always fails the test; pairs across pixel boundaries only make
// it fail more often.  Exact: it only decides what may be skipped.
inline bool QuietBlock(const std::uint8_t* p, int min_spread) {
#ifdef __SSE2__
  if (min_spread <= 0) return false;
  const __m128i below = _mm_set1_epi8(static_cast<char>(min_spread - 1));
  const __m128i zero = _mm_setzero_si128();
  __m128i loud = zero;
  for (int k = 0; k < 48; k += 16) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + k));
    for (int shift : {1, 2}) {
      // p + k + shift + 15 <= p + 49: the caller leaves two bytes of slack after the block.
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + k + shift));
      const __m128i diff = _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a));
      loud = _mm_or_si128(loud, _mm_subs_epu8(diff, below));
    }
  }
  return _mm_movemask_epi8(_mm_cmpeq_epi8(loud, zero)) == 0xFFFF;
#else
  (void)p;
  (void)min_spread;
  return false;
#endif
}

}  // namespace

std::vector<std::optional<cv::Point2d>> LandmarkDetector::Detect(const cv::Mat& frame) const {
  CV_Assert(frame.type() == CV_8UC3);
  const cv::Rect image(0, 0, frame.cols, frame.rows);
  const std::size_t n = specs_.size();
  std::vector<cv::Rect> regions(n);
  for (std::size_t i = 0; i < n; ++i) regions[i] = specs_[i].region & image;
  // Pass 1: sums of x, y and counts per landmark, over one (coarse) scan of the image.
  std::vector<double> sx(n, 0), sy(n, 0);
  std::vector<int> count(n, 0);
  const int step = std::max(1, options_.coarse_step);
  const std::uint8_t* lut = lut_.data();
  auto visit = [&](int x, int y, const std::uint8_t* p) {
    const std::uint8_t bits = lut[Quantise(p)];
    if (!bits) return;
    for (std::size_t i = 0; i < n; ++i) {
      if (!(bits & (1 << colour_of_[i])) || !regions[i].contains({x, y})) continue;
      sx[i] += x;
      sy[i] += y;
      ++count[i];
    }
  };
  for (int y = 0; y < frame.rows; y += step) {
    const std::uint8_t* row = frame.ptr<std::uint8_t>(y);
    int x = 0;
    if (step == 1) {
      // Blocks of 16 pixels that cannot hold a sticker pixel are skipped whole.  The last
      // block of a row stops 2 pixels short so the shifted loads stay within the row.
      for (; x + 18 <= frame.cols; x += 16) {
        const std::uint8_t* p = row + 3 * x;
        if (QuietBlock(p, min_spread_)) continue;
        for (int k = 0; k < 16; ++k) visit(x + k, y, p + 3 * k);
      }
    }
    for (; x < frame.cols; x += step) visit(x, y, row + 3 * x);
  }
  // Pass 2: the trimmed mean, over each landmark's ±trim window only.
  std::vector<std::optional<cv::Point2d>> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (count[i] * step * step < options_.min_pixels) continue;
    const double mx = sx[i] / count[i], my = sy[i] / count[i], t = options_.trim;
    const cv::Rect window = cv::Rect(cv::Point(static_cast<int>(std::floor(mx - t)),
                                               static_cast<int>(std::floor(my - t))),
                                     cv::Point(static_cast<int>(std::ceil(mx + t)) + 1,
                                               static_cast<int>(std::ceil(my + t)) + 1)) &
                            regions[i];
    double tx = 0, ty = 0;
    int tn = 0;
    for (int y = window.y; y < window.y + window.height; ++y) {
      const std::uint8_t* row = frame.ptr<std::uint8_t>(y);
      for (int x = window.x; x < window.x + window.width; ++x) {
        if (!(lut_[static_cast<std::size_t>(Quantise(row + 3 * x))] & (1 << colour_of_[i])))
          continue;
        if (std::abs(x - mx) > t || std::abs(y - my) > t) continue;
        tx += x;
        ty += y;
        ++tn;
      }
    }
    if (tn >= options_.min_pixels) out[i] = cv::Point2d(tx / tn, ty / tn);
  }
  return out;
}

}  // namespace oldex::robotd
