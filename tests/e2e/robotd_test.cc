// oldex-robotd's offline subcommands as a user runs them: render → detect, and the RCB-1
// emulator on a pty driven by `servo`.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "nlohmann/json.hpp"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace {

using Robotd = oldex::testing::ScratchDir;
using oldex::testing::RunCommand;

// ReadsUntil runs `command` until it prints `expected` (10 s at most); on a timeout, the
// failure names the last output.
::testing::AssertionResult ReadsUntil(const std::string& command, const std::string& expected) {
  std::string last;
  if (oldex::testing::WaitUntil(
          [&] {
            last = RunCommand(command).out;
            return last == expected;
          },
          std::chrono::seconds(10), std::chrono::milliseconds(50))) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "`" << command << "` printed '" << last << "' for 10 s, not '" << expected << "'";
}

TEST_F(Robotd, RenderThenDetectRecoversTheArmAngles) {
  const std::string png = (dir_ / "pose.png").string();
  auto r = RunCommand(std::string(ROBOTD) + " render --right 40,140 --left 90,160 --out " + png +
                      " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("right_hand "), std::string::npos) << r.out;
  r = RunCommand(std::string(ROBOTD) + " detect " + png + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["arms"]["right"]["theta2"].get<double>(), 40, 1);
  EXPECT_NEAR(j["arms"]["right"]["theta3"].get<double>(), 140, 1);
  EXPECT_NEAR(j["arms"]["left"]["theta2"].get<double>(), 90, 1);
  EXPECT_EQ(j["landmarks"].size(), 12u);
  // A hidden hand: missing, and no angle for that arm.
  r = RunCommand(std::string(ROBOTD) + " render --hide right_hand --out " + png +
                 " >/dev/null && " + ROBOTD + " detect " + png);
  const auto k = nlohmann::json::parse(r.out);
  EXPECT_TRUE(k["landmarks"]["right_hand"].is_null());
  EXPECT_TRUE(k["arms"]["right"].is_null());
  r = RunCommand(std::string(ROBOTD) + " render --right 40 --out " + png + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("THETA2,THETA3"), std::string::npos) << r.out;
}

TEST_F(Robotd, ServoCommandsDriveTheEmulatedBoardsOverAPty) {
  oldex::testing::ChildProcess emulator({ROBOTD, "emulate-rcb1"}, "/dev/");
  ASSERT_TRUE(emulator.started()) << emulator.log();
  const std::string pty = "/dev/" + emulator.ready_line();
  const std::string servo = std::string(ROBOTD) + " servo --serial " + pty;
  auto r = RunCommand(servo + " set 3=120 9=60 --speed 0 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // The servos move at their speed (30° at speed 0 ≈ 0.1 s): read until they are there.
  EXPECT_TRUE(ReadsUntil(servo + " read 2>&1", "90 90 120 90 90 90 90 90 60 90 90 90\n"));
  r = RunCommand(servo + " --board 7 read 2>&1");  // no such board on the line: it never answers
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("failed 4 tries"), std::string::npos) << r.out;
  r = RunCommand(std::string(ROBOTD) + " servo --serial /dev/oldex-none read 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

TEST_F(Robotd, FramesToASequenceThroughDetectAndAngles) {
  // A teacher raising its arm over 10 frames, one frame with the hand hidden (repaired).
  std::string pngs;
  for (int i = 0; i < 10; ++i) {
    const std::string png = (dir_ / ("f" + std::to_string(i) + ".png")).string();
    const std::string hide = i == 6 ? " --hide right_hand" : "";
    auto r = RunCommand(std::string(ROBOTD) + " render --right " + std::to_string(10 * i) + ",150" +
                        hide + " --out " + png + " >/dev/null 2>&1");
    ASSERT_EQ(r.exit_code, 0);
    pngs += " " + png;
  }
  auto r = RunCommand(std::string(ROBOTD) + " detect" + pngs + " | " + ROBOTD +
                      " angles --fps 10 --frames 4 --label cheer 2>" + (dir_ / "err").string());
  ASSERT_EQ(r.exit_code, 0) << r.out << oldex::testing::ReadFile(dir_ / "err");
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["label"], "cheer");
  EXPECT_EQ(j["joint_names"], nlohmann::json::array({"theta2", "theta3"}));
  ASSERT_EQ(j["frames"].size(), 4u);
  EXPECT_NEAR(j["frames"][3]["positions_deg"][0].get<double>(), 90, 1);
  EXPECT_NEAR(j["frames"][2]["positions_deg"][1].get<double>(), 150, 1);
  EXPECT_NE(oldex::testing::ReadFile(dir_ / "err").find("theta3: 1 missing"), std::string::npos);
  r = RunCommand("echo '{}' | " + std::string(ROBOTD) + " angles 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("stdin:1: not a line of `oldex-robotd detect`"), std::string::npos) << r.out;
}

TEST_F(Robotd, AHeartToHeartCsvPlaysAndStoresOnTheBoards) {
  oldex::testing::ChildProcess emulator({ROBOTD, "emulate-rcb1"}, "/dev/");
  ASSERT_TRUE(emulator.started()) << emulator.log();
  const std::string servo = std::string(ROBOTD) + " servo --serial /dev/" + emulator.ready_line();
  // Home is 90 everywhere on the emulator; channel 3 +30, channel 14 (board 1 channel 2) -20,
  // 225 = keep home.
  std::string row = "0,0,2";
  for (int c = 1; c <= 24; ++c) row += c == 3 ? ",30" : c == 14 ? ",-20" : ",225";
  const auto csv = Write("wave.csv", "name,x,speed,ch...\n" + row + "\n" + row + "\n");
  auto r = RunCommand(servo + " play-csv " + csv.string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "played 2 poses\n");
  EXPECT_TRUE(ReadsUntil(servo + " read", "90 90 120 90 90 90 90 90 90 90 90 90\n"));
  EXPECT_TRUE(ReadsUntil(servo + " --board 1 read", "90 70 90 90 90 90 90 90 90 90 90 90\n"));
  r = RunCommand(servo + " play-csv " + csv.string() + " --store 5 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "stored 2 poses as motion 5\n");
  r = RunCommand(servo + " play-csv " + Write("bad.csv", "h\n0,0,9,1\n").string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad.csv:2: 4 columns"), std::string::npos) << r.out;
  // Too long for a stored motion: the error names the file.
  std::string poses = "name,x,speed,ch...\n";
  for (int i = 0; i < 101; ++i) poses += row + "\n";
  const auto long_csv = Write("long.csv", poses);
  r = RunCommand(servo + " play-csv " + long_csv.string() + " --store 6 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("long.csv: 101 poses; a stored motion holds 100"), std::string::npos)
      << r.out;
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

// Settings by precedence: flags, then the file, then $OLDEX_SERVER (which a --config file
// without `server:` used to drop), then the defaults.
TEST_F(Robotd, RunTakesTheServerFromFlagsThenTheFileThenTheEnvironment) {
  const auto bare = Write("bare.yaml", "robot_id: r1\nsession: demo\nvirtual: true\n");
  const auto named = Write("named.yaml",
                           "robot_id: r1\nsession: demo\nvirtual: true\n"
                           "server: 10.0.0.2:5002\n");
  const std::string run = "OLDEX_SERVER=10.0.0.1:5001 " + std::string(ROBOTD) + " run --config ";
  auto r = RunCommand(run + bare.string() + " --check-config 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("server 10.0.0.1:5001,"), std::string::npos) << r.out;
  r = RunCommand(run + named.string() + " --check-config 2>&1");
  EXPECT_NE(r.out.find("server 10.0.0.2:5002,"), std::string::npos) << r.out;
  r = RunCommand(run + named.string() + " --server 10.0.0.3:5003 --check-config 2>&1");
  EXPECT_NE(r.out.find("server 10.0.0.3:5003,"), std::string::npos) << r.out;
}

// Crc32 is PNG's chunk checksum (ISO 3309), for the forged headers below.
std::uint32_t Crc32(std::string_view bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

// PngHeader is a PNG that claims `width` × `height` RGB pixels and has none.
std::string PngHeader(std::uint32_t width, std::uint32_t height) {
  auto be = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  const std::string ihdr = "IHDR" + be(width) + be(height) + std::string("\x08\x02\0\0\0", 5);
  const std::string idat = "IDAT\x78\x9c";  // a zlib header, no data: decoding never starts
  return std::string("\x89PNG\r\n\x1a\n", 8) + be(13) + ihdr + be(Crc32(ihdr)) + be(2) + idat +
         be(Crc32(idat)) + be(0) + "IEND" + be(Crc32("IEND"));
}

// Found by an audit of unseen input: each of these aborted `detect` (a header claiming ten
// billion pixels, a file name that is not UTF-8) or printed nothing for a file it could not read,
// which shifts every later frame's time in `angles`.
TEST_F(Robotd, DetectReadsAnImageOrSaysWhyNotAndNeverAborts) {
  const std::string png = (dir_ / "pose.png").string();
  ASSERT_EQ(RunCommand(std::string(ROBOTD) + " render --out " + png + " >/dev/null").exit_code, 0);
  const std::string huge = Write("huge.png", PngHeader(100000, 100000)).string();
  auto r = RunCommand(std::string(ROBOTD) + " detect " + huge + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(huge + ": not an image OpenCV can read"), std::string::npos) << r.out;
  for (const auto& [name, bytes] : {std::pair<std::string, std::string>{"text.png", "hello\n"},
                                    {"empty%d.png", PngHeader(64, 48)}}) {
    const std::string bad = Write(name, bytes).string();
    r = RunCommand(std::string(ROBOTD) + " detect " + png + " " + bad + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find(bad + " is neither an image nor a video OpenCV can read"),
              std::string::npos)
        << r.out;
  }
  // A video (written here with OpenCV, MJPG in AVI): one line per frame, read as a video.
  {
    const cv::Mat frame = cv::imread(png);
    ASSERT_FALSE(frame.empty());
    const std::string avi = (dir_ / "clip%d.avi").string();  // '%' is not a pattern here
    cv::VideoWriter w(avi, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, frame.size());
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 5; ++i) w.write(frame);
    w.release();
    r = RunCommand(std::string(ROBOTD) + " detect '" + avi + "' 2>" + (dir_ / "err").string());
    ASSERT_EQ(r.exit_code, 0) << r.out;
    EXPECT_EQ(oldex::testing::ReadFile(dir_ / "err"), "");
    std::istringstream lines(r.out);
    int n = 0;
    for (std::string line; std::getline(lines, line); ++n) {
      const auto j = nlohmann::json::parse(line);
      EXPECT_EQ(j["frame"], n);
      EXPECT_NEAR(j["arms"]["right"]["theta2"].get<double>(), 0, 1);
    }
    EXPECT_EQ(n, 5);
    // Cut short, it gives the frames it has and a warning that says how many are missing.
    std::string bytes = oldex::testing::ReadFile(avi);
    const std::string cut = (dir_ / "cut.avi").string();
    Write("cut.avi", bytes.substr(0, bytes.size() / 2));
    r = RunCommand(std::string(ROBOTD) + " detect " + cut + " 2>" + (dir_ / "err").string());
    EXPECT_EQ(r.exit_code, 0) << r.out;
    const std::string err = oldex::testing::ReadFile(dir_ / "err");
    EXPECT_NE(err.find(cut + ": warning: "), std::string::npos) << err;
    const std::size_t says = err.find(" frames read of the 5 the file says it has");
    ASSERT_NE(says, std::string::npos) << err;
    const std::size_t from = err.rfind(' ', says - 1) + 1;
    const int printed = static_cast<int>(std::count(r.out.begin(), r.out.end(), '\n'));
    EXPECT_EQ(err.substr(from, says - from), std::to_string(printed)) << err;
    EXPECT_LT(printed, 5);
  }
  const std::filesystem::path odd = dir_ / "caf\xe9.png";  // Latin-1
  std::filesystem::copy_file(png, odd);
  r = RunCommand(std::string(ROBOTD) + " detect '" + odd.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(nlohmann::json::parse(r.out)["source"].get<std::string>().find("caf\xef\xbf\xbd.png"),
            std::string::npos)
      << r.out;
}

TEST_F(Robotd, AnglesRefusesWhatIsNotACentreALabelThatIsNotUtf8AndTooFewLines) {
  const std::string angles = std::string(ROBOTD) + " angles";
  auto line = [](const std::string& shoulder) {
    return "{\"landmarks\":{\"right_shoulder\":" + shoulder +
           ",\"right_elbow\":[275,165],\"right_hand\":[275,220]}}";
  };
  for (const char* bad : {"[null,null]", "[\"a\",\"b\"]", "[1,2,3]", "{\"x\":1}"}) {
    const auto f = Write("bad.jsonl", line("[275,105]") + "\n" + line(bad) + "\n");
    const auto r = RunCommand(angles + " " + f.string() + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.out;
    EXPECT_NE(r.out.find(f.string() + ":2: landmark 'right_shoulder' is "), std::string::npos)
        << r.out;
  }
  auto r = RunCommand("echo '{\"landmarks\":null}' | " + angles + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  const auto good = Write("good.jsonl", line("[275,105]") + "\n" + line("[276,105]") + "\n");
  r = RunCommand(angles + " --frames 2 --label \"$(printf '\\377')\" " + good.string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--label: byte 1 is not UTF-8 text"), std::string::npos) << r.out;
  r = RunCommand(angles + " --fps nan " + good.string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--fps: must be a number from 0.1 to 10000, not nan"), std::string::npos)
      << r.out;
  r = RunCommand("head -1 " + good.string() + " | " + angles + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("needs at least 2 lines"), std::string::npos) << r.out;
  // Centres so far apart that the angle overflows: missing and counted, not NaN.
  const auto far = Write("far.jsonl", line("[275,105]") + "\n" + line("[1e308,1e308]") + "\n" +
                                          line("[277,105]") + "\n");
  r = RunCommand(angles + " --frames 3 " + far.string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("theta3: 1 missing"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("missing_joints"), std::string::npos) << r.out;  // repaired
  // The offline commands leave SIGTERM alone: a stuck read is stopped (143 = killed by it).
  r = RunCommand("sleep 5 | timeout --preserve-status -s TERM 1 " + angles + " 2>&1");
  EXPECT_EQ(r.exit_code, 143) << r.out;
}

TEST_F(Robotd, RenderTakesAnglesFrom0To180AndAnOddBlur) {
  const std::string render =
      std::string(ROBOTD) + " render --out " + (dir_ / "r.png").string() + " ";
  for (const char* arm : {"nan,180", "-10,180", "40,181", "0x10,90", "inf,90"}) {
    const auto r = RunCommand(render + "--right " + arm + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << arm << ": " << r.out;
    EXPECT_NE(r.out.find("degrees from 0 to 180"), std::string::npos) << r.out;
  }
  for (const char* blur : {"4", "-3", "2147483647"}) {
    const auto r = RunCommand(render + "--blur " + blur + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << blur << ": " << r.out;
    EXPECT_NE(r.out.find("--blur must be 0 or an odd number up to 99"), std::string::npos) << r.out;
  }
  for (const char* noise : {"nan", "-1", "inf"}) {
    EXPECT_EQ(RunCommand(render + "--noise " + noise + " 2>&1").exit_code, 2) << noise;
  }
  EXPECT_EQ(RunCommand(render + "--right 180,0 --blur 5 --noise 4 >/dev/null").exit_code, 0);
}

// Found by an audit: `--board 256 home` stored board 0's home (the id cut to a byte); the
// emulator spun on a core once its first client closed the line; `--link` deleted whatever
// was at its path.
TEST_F(Robotd, TheEmulatorIdlesBetweenClientsAndBoardIdsAreChecked) {
  const auto precious = Write("precious.txt", "keep me\n");
  auto r = RunCommand(std::string(ROBOTD) + " emulate-rcb1 --link " + precious.string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("exists and is not a symbolic link"), std::string::npos) << r.out;
  EXPECT_EQ(oldex::testing::ReadFile(precious), "keep me\n");
  EXPECT_EQ(RunCommand(std::string(ROBOTD) + " emulate-rcb1 --boards 0,32 2>&1").exit_code, 2);

  oldex::testing::ChildProcess emulator({ROBOTD, "emulate-rcb1"}, "/dev/");
  ASSERT_TRUE(emulator.started()) << emulator.log();
  const std::string servo = std::string(ROBOTD) + " servo --serial /dev/" + emulator.ready_line();
  for (const char* cmd : {"read", "home", "set 1=90"}) {
    r = RunCommand(servo + " --board 256 " + cmd + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("--board: Value 256 not in range 0 to 31"), std::string::npos) << r.out;
  }
  r = RunCommand(servo + " set 1=10 1=170 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("channel 1 is given twice"), std::string::npos) << r.out;
  ASSERT_EQ(RunCommand(servo + " read").exit_code, 0);  // a client opens the line and leaves
  auto cpu_ticks = [&] {
    std::ifstream stat("/proc/" + std::to_string(emulator.pid()) + "/stat");
    std::string field;
    long ticks = 0;
    for (int i = 1; i <= 15 && stat >> field; ++i) {
      if (i >= 14) ticks += std::stol(field);  // utime, stime
    }
    return ticks;
  };
  const long before = cpu_ticks();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  // Spinning took 40-90 % of a core; idle is a few hundred 5 ms sleeps a second.
  EXPECT_LT(cpu_ticks() - before, sysconf(_SC_CLK_TCK) / 4) << "CPU ticks in 1 s with no client";
  EXPECT_EQ(RunCommand(servo + " read").exit_code, 0);  // and the next client is served
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

}  // namespace
