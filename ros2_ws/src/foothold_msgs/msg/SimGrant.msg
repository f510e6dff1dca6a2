# Lockstep clearance from the robot supervisor to the simulator (docs/simulator.md).
# The simulator publishes no state stamped later than until_s, and drives the robot with the
# command given here (not cmd_vel), so a run does not depend on CPU speed.
float64 run_start_s    # sim time the simulator was held at when this run's reset came, s
float64 until_s        # the simulator may advance to this sim time, s
float64 linear_x       # walking speed of the run, m/s (as cmd_vel linear.x)
float64 angular_z      # yaw rate of the run, rad/s (as cmd_vel angular.z)
