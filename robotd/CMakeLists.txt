# robotd — the robot daemon.  So far: the KHR-1's RCB-1 serial protocol, driver and a board
# emulator on a pseudo-terminal (serial/).
oldex_library(oldex_rcb1 SOURCES serial/rcb1_protocol.cc serial/serial_port.cc
              serial/rcb1_driver.cc serial/rcb1_emulator.cc DEPS oldex_util absl::str_format)
oldex_library(oldex_vision SOURCES vision/landmarks.cc DEPS oldex_sim opencv_core opencv_imgproc)
oldex_library(oldex_motion SOURCES motion/track.cc)
oldex_executable(oldex-robotd SOURCES main.cc offline_commands.cc
                 DEPS oldex_vision oldex_rcb1 oldex_kinematics oldex_sim opencv_imgcodecs
                      opencv_videoio CLI11::CLI11 nlohmann_json::nlohmann_json)
