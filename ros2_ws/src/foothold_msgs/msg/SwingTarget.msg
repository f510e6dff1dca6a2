# Where the gait sends a swing that starts now (simulator -> recorder, topic swing_target).
# The recorder gives both points to the foot's next foothold (docs/recording_format.md).

std_msgs/Header header          # stamp = sim time the swing starts, frame_id = world
string foot_id                  # one of FootState's ids: LF, RF, LH, RH
geometry_msgs/Point nominal     # world frame, m: the crawl's own foothold (ball centre)
geometry_msgs/Point commanded   # world frame, m: the foothold the swing is sent to
