"""A ScoreFootholds server that answers slowly (argv[1] seconds) with the same slip for all.

Used to show that the simulator does not advance simulated time while it waits.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from foothold_msgs.srv import ScoreFootholds


def main() -> None:
    delay_s = float(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node('slow_scorer')

    def score(request, response):
        time.sleep(delay_s)  # the slow model
        response.predicted_slip_m = [0.01] * len(request.candidates)
        response.valid = [True] * len(request.candidates)
        response.model, response.success = 'slow_standin', True
        print(f'answered {request.foot_id} {len(request.candidates)}', flush=True)
        return response

    node.create_service(ScoreFootholds, 'score_footholds', score)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
