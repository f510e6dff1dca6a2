# State of one ball foot and its contact with the terrain.

# Foot identifiers, in the order QuadrupedState lists them.
string LF = "LF"
string RF = "RF"
string LH = "LH"
string RH = "RH"

string foot_id                  # one of LF, RF, LH, RH
bool in_contact                 # true while the foot touches the terrain
geometry_msgs/Point contact_position        # world frame, m (foot centre when in the air)
geometry_msgs/Point foot_position           # world frame, m, centre of the ball foot (always)
geometry_msgs/Quaternion foot_orientation   # world frame
geometry_msgs/Vector3 contact_force         # world frame, N, acting on the foot
geometry_msgs/Vector3 contact_torque        # world frame, N m, about the contact point
