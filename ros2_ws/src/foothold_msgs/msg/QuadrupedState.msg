# Full state of the simulated quadruped, stamped with sim time in the world frame.

# State flags: anything but OK means the sample must not be used as normal data.
uint8 STATUS_OK = 0
uint8 STATUS_NAN = 1            # a NaN appeared in the physics state
uint8 STATUS_EXPLODED = 2       # velocities beyond any physical motion of the robot
uint8 STATUS_BELOW_TERRAIN = 3  # the body fell through the ground

std_msgs/Header header          # stamp = sim time, frame_id = world
uint64 sequence                 # +1 per published state; gaps are dropped messages
uint8 status
string status_message

geometry_msgs/Pose body_pose    # world frame, m
geometry_msgs/Twist body_twist  # world frame, m/s and rad/s

string[] joint_names            # 12 joints: <foot>_HAA, <foot>_HFE, <foot>_KFE
float64[] joint_positions       # rad
float64[] joint_velocities      # rad/s
float64[] joint_efforts         # N m

FootState[4] feet               # LF, RF, LH, RH
