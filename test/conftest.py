"""Session-wide safety net for every test under test/.

DDS must never leave this machine: whatever started pytest (scripts/test.sh,
colcon test, or a plain ``pytest``), ROS 2 discovery is limited to localhost,
and the run gets a domain id of its own unless one was chosen already.
Tests that start ROS nodes still set their own ``ROS_DOMAIN_ID`` (see
docs/design.md); this only covers the default.
"""

import os

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
# 1..101: valid for Fast DDS with default ports, and never the default 0.
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 101 + 1))
