# robotd — the robot daemon: RCB-1 serial protocol, driver and board emulator (serial/),
# landmark detection (vision/), tracks and sequences (motion/), frame sources (camera/),
# joint map and motion playback (body/), the link to the server (link/), and oldex-robotd.
find_package(yaml-cpp REQUIRED)
oldex_library(oldex_rcb1 SOURCES serial/rcb1_protocol.cc serial/serial_port.cc
              serial/rcb1_driver.cc serial/rcb1_emulator.cc DEPS oldex_util absl::str_format)
oldex_library(oldex_vision SOURCES vision/landmarks.cc DEPS oldex_stickers opencv_core opencv_imgproc)
oldex_library(oldex_motion SOURCES motion/track.cc motion/sequencer.cc
              DEPS oldex_vision oldex_kinematics oldex_behavior spdlog::spdlog)
oldex_library(oldex_camera SOURCES camera/frame_source.cc
              DEPS oldex_sim oldex_behavior opencv_imgcodecs opencv_videoio opencv_imgproc
                   spdlog::spdlog)
oldex_library(oldex_body SOURCES body/joint_map.cc body/performer.cc body/hth_motion.cc body/body.cc
              DEPS oldex_rcb1 oldex_behavior yaml-cpp spdlog::spdlog)
oldex_library(oldex_link SOURCES link/link_client.cc DEPS oldex_api_proto oldex_net spdlog::spdlog)
oldex_library(oldex_robotd SOURCES daemon.cc
              DEPS oldex_body oldex_camera oldex_motion oldex_link oldex_api_convert)
oldex_executable(oldex-robotd SOURCES main.cc offline_commands.cc
                 DEPS oldex_robotd oldex_motion oldex_body oldex_vision oldex_rcb1 oldex_kinematics oldex_sim
                      opencv_imgcodecs opencv_videoio CLI11::CLI11 nlohmann_json::nlohmann_json)
