"""ROS helpers both nodes (and the demo) need; the only ROS code in potgame_shared."""
