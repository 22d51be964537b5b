# A Pioneer 3-DX with a SICK LMS111 on top and a Sony EVI-D70 pan-tilt camera, the paper's
# robot (docs/robot-file.md, docs/hardware.md).
#   mission-control serve --robot docs/robots/pioneer-3dx.yaml
name: pioneer-3dx

hardware:
  # The base's microcontroller on the robot's serial port (P2OS at 9600 baud; ARCOS
  # firmware answers at 38400 or 115200). Or a serial-to-Ethernet bridge:
  #   link: {type: tcp, address: "192.168.1.20:8101"}
  base:
    link: {type: serial, path: /dev/ttyUSB0, baud: 9600}
    model: p3dx-sh
    # The base is reported silent when no status packet came for this long (it sends one
    # every 100 ms), and our keep-alive goes out this often.
    silent_timeout_s: 0.5
    pulse_period_s: 0.5

  # The scanner on its factory address; port 2111 speaks CoLa A (ASCII), 2112 CoLa B (binary).
  laser:
    link: {type: tcp, address: "192.168.0.1:2112"}
    model: lms1xx
    dialect: cola_b
    # robot_from_laser: 16 cm ahead of the centre of rotation, facing forward.
    laser_in_robot: {x: 0.16, y: 0.0, theta: 0.0}
    expected_beams: 541
    silent_timeout_s: 0.5

  # The head on its own RS-232 port (VISCA at 9600 baud, camera address 1). VISCA over IP:
  #   link: {type: udp, address: "192.168.0.100:52381"}
  head:
    link: {type: serial, path: /dev/ttyUSB1, baud: 9600}
    model: evi_d70
    address: 1
    inquiry_period_s: 0.1

  # Our limits, below the robot's own: the driver clamps every command to the lower of the
  # two, whatever the engine asks.
  limits: {max_linear_m_s: 0.4, max_angular_rad_s: 1.0}
  # The base is stopped when no velocity command came for this long (our watchdog; P2OS has
  # its own, of about 2 s).
  command_timeout_s: 0.5
  # Reconnection after a dropped link: 0.1 s, doubling up to 5 s.
  backoff: {initial_s: 0.1, max_s: 5.0, handshake_timeout_s: 2.0}
  # What the engine plans with; a missing field keeps the Pioneer 3-DX default. The head's
  # pan axis sits 12 cm ahead of the centre: camera poses are reported from there.
  spec:
    radius_m: 0.26
    camera:
      hfov_rad: 0.84
      head_in_robot: {x: 0.12, y: 0.0, theta: 0.0}

# The head's video through a USB capture card (or an IP camera's stream: source:
# "http://192.168.0.100/video.mjpg"). Each frame is recognised (OpenCV) and tagged with the
# head's pan angle and the robot's pose when it was taken (docs/hardware.md, Camera).
camera:
  source: /dev/video0
  image_width_px: 640
  image_height_px: 480
  latency_s: 0.05
  recognise_period_s: 0.5
