"""Python helpers of foothold_msgs (like sensor_msgs_py for sensor_msgs)."""
