# A real Kondo KHR-1: two RCB-1 boards on a USB serial adapter, a camera facing the teacher.
# Check it with: oldex-robotd run --config khr1.yaml --check-config
robot_id: khr1-a
server: oldex.lab.example:50051
session: lab
camera: /dev/video0           # or 0, firewire:0 (IIDC), a video file, frames/%04d.png
serial: /dev/ttyUSB0
dtr_low: true                 # the Kondo ICS-PC cable needs DTR held low
joints:
  # The right arm (docs/rcb1.md §2: board 0 channel 7 shoulder pitch, 9 elbow).
  # Sign and offset are a starting point, NOT measured: no source gives them.  Calibrate with
  #   oldex-robotd servo --serial /dev/ttyUSB0 set 7=175 9=90
  # and adjust until theta2 = 0 hangs the arm down and theta3 = 180 straightens the elbow.
  theta2: {board: 0, channel: 7, sign: -1, offset: 175, min: 5, max: 175}
  theta3: {board: 0, channel: 9, sign: 1, offset: -90, min: 0, max: 180}
