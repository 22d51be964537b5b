# A ROS robot (ROS 1 or ROS 2) through rosbridge: a TurtleBot-class base with a 2D laser and
# no pan head (docs/robot-file.md, docs/rosbridge.md). On the robot:
#   ROS 1: roslaunch rosbridge_server rosbridge_websocket.launch
#   ROS 2: ros2 launch rosbridge_server rosbridge_websocket_launch.xml
# then here:
#   mission-control serve --robot docs/robots/ros-robot.yaml
name: turtlebot

rosbridge:
  url: "ws://192.168.1.42:9090"
  scan_topic: /scan
  # Odometry from nav_msgs/Odometry; or `odom_source: tf` to read odom -> base_link on /tf.
  odom_source: odometry
  odom_topic: /odom
  odom_frame: odom
  base_frame: base_link
  cmd_vel_topic: /cmd_vel
  # Take the scanner's mount from /tf_static (base_link -> the scan's frame_id) rather than
  # giving laser_in_robot here.
  laser_from_tf: true
  radius_m: 0.18
  # The driver clamps every Twist to these, publishes the last one at 10 Hz (base
  # controllers expect a steady stream) and a zero Twist after 0.5 s without a command.
  max_linear_m_s: 0.25
  max_angular_rad_s: 1.0
  command_timeout_s: 0.5
  # A topic silent this long holds the mission (the robot stopped) until it speaks again.
  silence_timeout_s: 1.0
  backoff: {initial_s: 0.5, max_s: 5.0, factor: 2.0}
  # A pan head, when the robot has one: its angle (std_msgs/Float64, radians, positive left)
  # and where pan targets go.
  # pan_topic: /head/pan
  # pan_command_topic: /head/pan_cmd
  # The camera's optics and where its (pan) axis sits on the base; a missing field keeps
  # its default.
  camera:
    hfov_rad: 1.05
    head_in_robot: {x: 0.05, y: 0.0, theta: 0.0}

# A camera on the robot, e.g. through web_video_server's MJPEG stream of an image topic:
# camera:
#   source: "http://192.168.1.42:8080/stream?topic=/camera/image_raw"
#   image_width_px: 640
#   image_height_px: 480
