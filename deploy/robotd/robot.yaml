# oldex-robotd run --config robot.yaml — one robot's daemon.  Flags win over this file.
# Check it with: oldex-robotd run --config robot.yaml --check-config
# This example is a virtual robot (no hardware); deploy/robotd/khr1.yaml is a real KHR-1.
robot_id: r1                  # [A-Za-z0-9_.-]{1,64}, unique among the server's robots
server: 127.0.0.1:50051       # oldex-server's address
session: demo                 # the session its observations train (oldexctl create demo)
virtual: true                 # virtual body: RCB-1 emulator on a pty, virtual camera
time_scale: 1                 # virtual only: run this many times faster than real time
buffer_limit: 4096            # unacknowledged observations kept for re-sending
# Security (docs/security.md): TLS to a server on another host, and this robot's token
# (oldexctl token create --role robot --robot r1 --sessions demo --out r1.token).
# tls: {ca: /etc/oldex/ca.pem, cert: /etc/oldex/r1.pem, key: /etc/oldex/r1.key}
# token_file: /etc/oldex/r1.token
servo_error:                  # virtual only: servos settle at target + sign*scale*D + u*noise*D,
  scale: 1.0                  #   D = Table I's error at that angle, u uniform in [-1, 1]
  noise: 1.0
  seed: 1
  sign: {theta2: 1, theta3: 1}  #   per joint of joints: below, 1 or -1 (default 1)
render:                       # virtual only: the camera's image noise (grey levels) and blur
  noise: 2
  blur: 3
joints:                       # joint -> RCB-1 board and channel (1..12), servo = offset + sign*angle
  theta2: {board: 0, channel: 7, sign: 1, offset: 0, min: 0, max: 180}
  theta3: {board: 0, channel: 9, sign: 1, offset: 0, min: 0, max: 180}
