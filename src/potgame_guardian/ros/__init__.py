"""``guardian_node``: the ROS layer of the guardian."""
