"""The topics of a recording and their ROS 2 message types (no ROS library needed)."""

IMAGE_TOPIC = "/camera/image_raw"
CAMERA_INFO_TOPIC = "/camera/camera_info"
TARGET_IMAGE_TOPIC = "/homovis/target_image"
RUN_TOPIC = "/homovis/run"
# topic -> message type, in the order a recording registers them
TYPES = {
    RUN_TOPIC: "std_msgs/msg/String",
    TARGET_IMAGE_TOPIC: "sensor_msgs/msg/Image",
    IMAGE_TOPIC: "sensor_msgs/msg/Image",
    CAMERA_INFO_TOPIC: "sensor_msgs/msg/CameraInfo",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/homovis/homography": "std_msgs/msg/Float64MultiArray",
    "/homovis/measurement": "std_msgs/msg/Float64MultiArray",
    "/homovis/status": "std_msgs/msg/String",
}
# the entries of /homovis/measurement, as its layout labels them
MEASUREMENT_FIELDS = ("h13_px", "h33", "phi_rad", "phi_t_rad", "h13_d_px", "h33_d")
