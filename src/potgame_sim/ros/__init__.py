"""ROS 2 layer of the simulator (rclpy): :mod:`potgame_sim.ros.sim_node`."""
