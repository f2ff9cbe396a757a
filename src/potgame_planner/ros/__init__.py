"""ROS 2 layer of the planner: ``planner_node`` and the closed-loop demo runner.

Only this subpackage imports rclpy; the maths lives in :mod:`potgame_planner`.
"""
