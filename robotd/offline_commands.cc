#include "robotd/offline_commands.h"

#include <signal.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <set>

#include <google/protobuf/util/json_util.h>

#include <fstream>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "common/api/sequence_proto.h"
#include "common/kinematics/arm.h"
#include "common/sim/virtual_robot.h"
#include "common/stickers/stickers.h"
#include "common/util/cli_checks.h"
#include "common/util/exit_codes.h"
#include "common/util/stop_signals.h"
#include "common/util/strings.h"
#include "nlohmann/json.hpp"
#include "robotd/body/hth_motion.h"
#include "robotd/motion/sequencer.h"
#include "robotd/serial/rcb1_driver.h"
#include "robotd/serial/rcb1_emulator.h"
#include "robotd/vision/landmarks.h"

namespace oldex::robotd {
namespace {

[[noreturn]] void Fail(const std::string& message, int code = 1) {
  std::fflush(stdout);
  std::fprintf(stderr, "oldex-robotd: error: %s\n", message.c_str());
  std::exit(code);
}

// Fail with the exit code of the error's kind: a request the protocol refuses is a usage
// error, a board that does not answer (or a line that went away) is unreachable.
[[noreturn]] void Fail(const absl::Status& s) {
  switch (s.code()) {
    case absl::StatusCode::kInvalidArgument:
      Fail(std::string(s.message()), util::kExitUsage);
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
      Fail(std::string(s.message()), util::kExitUnreachable);
    default:
      Fail(std::string(s.message()), util::kExitRefused);
  }
}

// DetectFrame prints one JSON line: the frame's landmarks and the left/right arm angles.
void DetectFrame(const LandmarkDetector& d, const cv::Mat& frame, const std::string& source,
                 int index) {
  const auto got = d.Detect(frame);
  nlohmann::json marks = nlohmann::json::object(), arms = nlohmann::json::object();
  for (std::size_t i = 0; i < got.size(); ++i) {
    marks[d.specs()[i].name] =
        got[i] ? nlohmann::json::array({got[i]->x, got[i]->y}) : nlohmann::json(nullptr);
  }
  // Arms: shoulder, elbow, hand are landmarks 0-2 (left) and 3-5 (right).
  for (auto [name, base] : {std::pair{"left", 0}, std::pair{"right", 3}}) {
    arms[name] = nullptr;
    if (!got[base] || !got[base + 1] || !got[base + 2]) continue;
    if (auto o = kinematics::ArmFromLandmarks({got[base]->x, got[base]->y},
                                              {got[base + 1]->x, got[base + 1]->y},
                                              {got[base + 2]->x, got[base + 2]->y})) {
      arms[name] = {
          {"theta2", o->theta2_deg}, {"theta3", o->theta3_deg}, {"a2", o->a2}, {"a3", o->a3}};
    }
  }
  const nlohmann::json line = {
      {"source", source}, {"frame", index}, {"landmarks", marks}, {"arms", arms}};
  // A file name need not be UTF-8; its other bytes are written as U+FFFD.
  std::printf("%s\n", line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
}

// ReadImage reads an image file, or an empty Mat if it is not one.  OpenCV throws for some
// files it cannot read (a header claiming more pixels than CV_IO_MAX_IMAGE_PIXELS).
cv::Mat ReadImage(const std::string& path) {
  try {
    return cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    Fail(path + ": not an image OpenCV can read (" + e.msg + ")", util::kExitUsage);
  }
}

// OpenVideo opens a video file with a backend that reads files as videos: not OpenCV's image
// sequence reader, which takes a name with '%' as a pattern and a text file as a sequence of
// no frames.
cv::VideoCapture OpenVideo(const std::string& path) {
  for (const int api : {cv::CAP_FFMPEG, cv::CAP_GSTREAMER}) {
    try {
      cv::VideoCapture video(path, api);
      if (video.isOpened()) return video;
    } catch (const cv::Exception&) {
      // not this backend's
    }
  }
  Fail(path + " is neither an image nor a video OpenCV can read", util::kExitUsage);
}

void AddDetect(CLI::App& app) {
  auto inputs = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "detect",
      "Find the twelve sticker landmarks in images or videos; one JSON line per frame "
      "with the centres (null = missing) and the arm angles they imply.");
  cmd->add_option("INPUT", *inputs, "image files, or videos (any format OpenCV reads)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->footer(
      "Example:\n  oldex-robotd render --right 40,140 --out f.png && oldex-robotd detect f.png");
  cmd->callback([inputs] {
    for (const std::string& in : *inputs) {
      cv::Mat image = ReadImage(in);
      if (!image.empty()) {
        DetectFrame(LandmarkDetector(PaperLandmarks(image.cols, image.rows)), image, in, 0);
        continue;
      }
      cv::VideoCapture video = OpenVideo(in);
      std::unique_ptr<LandmarkDetector> d;
      cv::Mat frame;
      int skipped = 0, read = 0;
      for (int i = 0; video.read(frame); ++i) {
        ++read;
        if (frame.empty() || frame.type() != CV_8UC3) {
          ++skipped;
          continue;
        }
        if (!d) d = std::make_unique<LandmarkDetector>(PaperLandmarks(frame.cols, frame.rows));
        DetectFrame(*d, frame, in, i);
      }
      if (read == skipped) {
        Fail(in + " is neither an image nor a video OpenCV can read (no frame of it could be read)",
             util::kExitUsage);
      }
      if (skipped)
        std::fprintf(stderr, "oldex-robotd: %s: %d unreadable frames skipped\n", in.c_str(),
                     skipped);
      // A video cut short or damaged mid-way ends as if it were over: say so where the file
      // says how many frames it has (a container's count may be an estimate, so only a warning).
      const double count = std::floor(video.get(cv::CAP_PROP_FRAME_COUNT));  // may be fractional
      if (count > read) {
        std::fprintf(stderr,
                     "oldex-robotd: %s: warning: %d frames read of the %.0f the file says it "
                     "has; the rest could not be decoded (cut short or damaged?)\n",
                     in.c_str(), read, count);
      }
    }
  });
}

void AddAngles(CLI::App& app) {
  struct Args {
    std::vector<std::string> inputs;
    double fps = 30;
    int frames = 15;
    std::string label;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "angles",
      "Landmarks to a joint sequence: reads `detect`'s JSON lines (files or stdin), takes the "
      "right arm's angles per frame, repairs gaps and impossible jumps, resamples to --frames "
      "and prints one oldex.v1.JointSequence as JSON (what `oldexctl classify` reads).");
  cmd->add_option("INPUT", a->inputs, "JSON-lines files from detect (default: stdin)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--fps", a->fps, "the frames' rate (line k is at k / fps seconds)")
      ->check(util::NumberIn(0.1, 10000))
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "frames of the sequence")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  cmd->add_option("--label", a->label, "the behaviour's name, if known");
  cmd->footer(
      "Example:\n  oldex-robotd detect frames/*.png | oldex-robotd angles --fps 15 --label "
      "waving > seq.json");
  cmd->callback([a] {
    // A sequence's label travels as a protobuf string, which must be UTF-8.
    if (const auto at = util::Utf8ErrorAt(a->label)) {
      Fail(absl::StrFormat("--label: byte %d is not UTF-8 text (or is a NUL)", *at + 1), 2);
    }
    const LandmarkDetector detector(PaperLandmarks(640, 480));
    Sequencer seq(detector);
    int k = 0;
    auto read = [&](std::istream& in, const std::string& name) {
      std::string line;
      for (int n = 1; std::getline(in, line); ++n) {
        if (line.empty()) continue;
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded() || !j.contains("landmarks") || !j["landmarks"].is_object()) {
          Fail(absl::StrFormat("%s:%d: not a line of `oldex-robotd detect`", name, n), 2);
        }
        std::vector<std::optional<cv::Point2d>> centres;
        for (const LandmarkSpec& spec : detector.specs()) {
          const auto& c = j["landmarks"].value(spec.name, nlohmann::json());
          if (c.is_null()) {
            centres.push_back(std::nullopt);
          } else if (c.is_array() && c.size() == 2 && c[0].is_number() && c[1].is_number()) {
            centres.push_back(cv::Point2d(c[0].get<double>(), c[1].get<double>()));
          } else {
            Fail(absl::StrFormat("%s:%d: landmark '%s' is %s; a centre is [x, y] or null", name, n,
                                 spec.name,
                                 c.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)),
                 2);
          }
        }
        seq.AddCentres(k++ / a->fps, centres);
      }
      if (in.bad()) Fail(name + ": read error", 2);
    };
    if (a->inputs.empty()) read(std::cin, "stdin");
    for (const std::string& f : a->inputs) {
      std::ifstream in(f);
      if (!in) Fail("cannot open " + f, 2);
      read(in, f);
    }
    if (k < 2) {
      Fail(absl::StrFormat("a sequence needs at least 2 lines of `oldex-robotd detect`; got %d", k),
           2);
    }
    auto r = seq.Finish(0, (k - 1) / a->fps, a->frames);
    if (!r.ok()) Fail(std::string(r.status().message()));
    for (const auto& [joint, st] : r->repairs) {
      std::fprintf(stderr, "%s: %d missing and %d too-fast samples repaired, %d unrepairable\n",
                   joint.c_str(), st.indeterminable, st.too_fast, st.unrepairable);
    }
    r->sequence.label = a->label;
    std::string out;
    google::protobuf::util::JsonPrintOptions o;
    o.preserve_proto_field_names = true;
    if (auto s = google::protobuf::util::MessageToJsonString(api::ToProto(r->sequence), &out, o);
        !s.ok()) {
      Fail("the sequence cannot be written as JSON: " + s.ToString());
    }
    std::printf("%s\n", out.c_str());
  });
}

// ParseDegrees reads a decimal number of degrees from 0 to 180 (the ranges of both angles).
std::optional<double> ParseDegrees(std::string_view text) {
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !(v >= 0 && v <= 180)) {
    return std::nullopt;
  }
  return v;
}

sim::ArmPose ParseArm(const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  std::optional<double> t2, t3;
  if (parts.size() == 2) t2 = ParseDegrees(parts[0]), t3 = ParseDegrees(parts[1]);
  if (!t2 || !t3) {
    Fail("an arm is THETA2,THETA3 in degrees from 0 to 180, e.g. 40,140; got '" + text + "'", 2);
  }
  return {.theta2_deg = *t2, .theta3_deg = *t3};
}

void AddRender(CLI::App& app) {
  struct Args {
    std::string left = "0,180", right = "0,180", out;
    double noise = 0;
    int blur = 0;
    std::vector<std::string> hide;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Draw the virtual robot at a pose (theta2 from hanging, theta3 interior elbow "
      "angle) as a 640x480 image, with the sticker centres on stdout.");
  cmd->add_option("--left", a->left, "left arm THETA2,THETA3")->capture_default_str();
  cmd->add_option("--right", a->right, "right arm THETA2,THETA3")->capture_default_str();
  cmd->add_option("--noise", a->noise, "pixel noise sigma, grey levels")
      ->check(util::NumberIn(0, sim::kMaxNoiseSigma))
      ->capture_default_str();
  cmd->add_option("--blur", a->blur, "Gaussian blur kernel: 0 (none) or odd, up to 99")
      ->capture_default_str();
  cmd->add_option("--hide", a->hide, "landmarks not drawn, e.g. right_hand")->delimiter(',');
  cmd->add_option("--out", a->out, "image file (.png, .jpg, ...)")->required();
  cmd->callback([a] {
    if (!sim::IsBlurKernel(a->blur)) {
      Fail(absl::StrFormat("--blur must be 0 or an odd number up to 99; got %d", a->blur), 2);
    }
    sim::RenderOptions o{.noise_sigma = a->noise, .blur = a->blur};
    for (const std::string& h : a->hide) {
      const auto& names = stickers::LandmarkNames();
      if (std::find(names.begin(), names.end(), h) == names.end())
        Fail("no landmark '" + h + "'", 2);
      o.hidden.insert(h);
    }
    const sim::RenderedFrame f =
        sim::VirtualRobot(o).Render({ParseArm(a->left), ParseArm(a->right)});
    if (!cv::imwrite(a->out, f.image)) Fail("cannot write " + a->out, util::kExitUsage);
    for (const auto& [name, c] : f.centres) std::printf("%s %.2f %.2f\n", name.c_str(), c.x, c.y);
  });
}

void AddEmulator(CLI::App& app) {
  auto boards = std::make_shared<std::vector<int>>(std::vector<int>{0, 1});
  CLI::App* cmd = app.add_subcommand(
      "emulate-rcb1",
      "Run RCB-1 boards on a pseudo-terminal; prints its path, then serves until "
      "interrupted (SIGINT/SIGTERM).");
  cmd->add_option("--boards", *boards, "board ids on the line (0..31)")
      ->delimiter(',')
      ->check(CLI::Range(0, rcb1::kMaxBoardId))
      ->capture_default_str();
  auto link = std::make_shared<std::string>();
  cmd->add_option("--link", *link,
                  "also make PATH a symbolic link to the pseudo-terminal (replacing an old "
                  "link, never anything else), so a daemon finds the line at the same path after "
                  "a restart, as with a USB adapter; removed on exit");
  cmd->callback([boards, link] {
    const sigset_t signals = util::BlockStopSignals();  // before the emulator's thread starts
    if (!link->empty()) {
      std::error_code ec;
      const auto st = std::filesystem::symlink_status(*link, ec);
      if (std::filesystem::exists(st) && !std::filesystem::is_symlink(st)) {
        Fail("--link " + *link + " exists and is not a symbolic link; it is left alone", 2);
      }
    }
    rcb1::PtyRcb1 pty(*boards);
    if (!pty.ok()) Fail("cannot open a pseudo-terminal");
    if (!link->empty()) {
      std::error_code ec;
      std::filesystem::remove(*link, ec);
      std::filesystem::create_symlink(pty.path(), *link, ec);
      if (ec) Fail("cannot link " + *link + " to " + pty.path() + ": " + ec.message());
    }
    std::printf("%s\n", pty.path().c_str());
    std::fflush(stdout);
    int sig = 0;
    sigwait(&signals, &sig);
    if (!link->empty()) std::filesystem::remove(*link);
    std::fprintf(stderr, "oldex-robotd: emulator stopped after %llu requests\n",
                 static_cast<unsigned long long>(pty.requests()));
  });
}

rcb1::Positions ParsePositions(const std::vector<std::string>& items) {
  rcb1::Positions p;
  p.fill(90);
  std::set<int> given;
  for (const std::string& item : items) {
    const std::vector<std::string> kv = absl::StrSplit(item, '=');
    int ch = 0, deg = 0;
    if (kv.size() != 2 || !absl::SimpleAtoi(kv[0], &ch) || !absl::SimpleAtoi(kv[1], &deg) ||
        ch < 1 || ch > rcb1::kChannels || deg < 0 || deg > 180) {
      Fail(
          "a position is CHANNEL=DEGREES with channel 1..12 and 0..180 degrees; got '" + item + "'",
          2);
    }
    if (!given.insert(ch).second) {
      Fail(absl::StrFormat("channel %d is given twice ('%s'); which position is meant?", ch, item),
           2);
    }
    p[static_cast<std::size_t>(ch - 1)] = static_cast<std::uint8_t>(deg);
  }
  return p;
}

void AddServo(CLI::App& app) {
  struct Args {
    std::string serial;
    int board = 0, speed = 4, motion = 0;
    std::vector<std::string> positions;
    bool dtr_low = true;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "servo", "Talk to RCB-1 boards directly, for calibration and checks: read, home, set, play.");
  cmd->require_subcommand(1);
  cmd->add_option("--serial", a->serial, "serial device, e.g. /dev/ttyUSB0 (or an emulator's pty)")
      ->required();
  cmd->add_option("--board", a->board, "board id 0..31 (0: arms, 1: legs on a KHR-1)")
      ->check(CLI::Range(0, rcb1::kMaxBoardId))
      ->capture_default_str();
  cmd->add_flag("!--no-dtr-low", a->dtr_low, "do not hold DTR low (only for non-Kondo cables)");
  auto driver = [a] {
    auto port = SerialPort::Open(a->serial, {.dtr_low = a->dtr_low});
    if (!port.ok()) Fail(std::string(port.status().message()), util::kExitUnreachable);
    return rcb1::Rcb1Driver(*std::move(port));
  };
  auto print = [](const rcb1::Positions& p) {
    for (std::size_t c = 0; c < p.size(); ++c) std::printf("%s%d", c ? " " : "", p[c]);
    std::printf("\n");
  };
  cmd->add_subcommand("read", "print the board's 12 positions (degrees)")->callback([=] {
    auto d = driver();
    auto p = d.GetPositions(a->board);
    if (!p.ok()) Fail(p.status());
    print(*p);
  });
  cmd->add_subcommand("home", "store the current pose as the board's home")->callback([=] {
    auto d = driver();
    if (auto s = d.SetHome(a->board); !s.ok()) Fail(s);
  });
  CLI::App* set = cmd->add_subcommand("set", "move channels: CHANNEL=DEGREES..., others to 90");
  set->add_option("POSITION", a->positions, "e.g. 3=120 9=60")->required();
  set->add_option("--speed", a->speed, "0 (fastest) .. 7")
      ->check(CLI::Range(0, 7))
      ->capture_default_str();
  set->callback([=] {
    auto d = driver();
    if (auto s = d.SetPositions(a->board, a->speed, ParsePositions(a->positions)); !s.ok()) {
      Fail(s);
    }
  });
  auto csv = std::make_shared<std::string>();
  auto store = std::make_shared<int>(-1);
  CLI::App* play_csv = cmd->add_subcommand(
      "play-csv",
      "play a HeartToHeart CSV motion (positions relative to each board's home) on boards 0 "
      "and 1, or --store it as motion N");
  play_csv->add_option("FILE", *csv, "HeartToHeart CSV export")
      ->required()
      ->check(CLI::ExistingFile);
  play_csv->add_option("--store", *store, "write it to the boards as motion N (0..39) instead")
      ->check(CLI::Range(0, 39));
  play_csv->callback([=] {
    auto poses = ReadHthCsv(*csv);
    if (!poses.ok()) Fail(std::string(poses.status().message()), util::kExitUsage);
    if (absl::Status s = StorableHth(*poses); *store >= 0 && !s.ok()) {
      Fail(absl::StrCat(*csv, ": ", s.message()), util::kExitUsage);
    }
    auto d = driver();
    KhrHome home;
    for (int board : {0, 1}) {
      auto h = d.GetHome(board);
      if (!h.ok()) Fail(h.status());
      home[static_cast<std::size_t>(board)] = *h;
    }
    const absl::Status s =
        *store >= 0 ? StoreHth(d, *poses, home, *store) : PlayHth(d, *poses, home);
    if (!s.ok()) Fail(s);
    std::printf("%s %zu poses%s\n", *store >= 0 ? "stored" : "played", poses->size(),
                *store >= 0 ? absl::StrFormat(" as motion %d", *store).c_str() : "");
  });
  CLI::App* play = cmd->add_subcommand("play", "play stored motion N on boards 0 and 1");
  play->add_option("N", a->motion, "motion 0..39")->required()->check(CLI::Range(0, 39));
  play->callback([=] {
    auto d = driver();
    if (auto s = d.PlayMotion({0, 1}, a->motion); !s.ok()) Fail(s);
  });
}

}  // namespace

void AddOfflineCommands(CLI::App& app) {
  AddDetect(app);
  AddAngles(app);
  AddRender(app);
  AddEmulator(app);
  AddServo(app);
}

}  // namespace oldex::robotd
