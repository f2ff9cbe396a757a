"""ROS helpers the nodes and the demo share (the only part of :mod:`potgame_shared` that imports ROS).

- :mod:`~potgame_shared.ros.parameters`: refuse parameter overrides a node
  never declared (ROS 2 would silently ignore a typo);
- :mod:`~potgame_shared.ros.share`: the package's installed files
  (``share/potgame``) and the one default scenario path;
- :mod:`~potgame_shared.ros.stamps`: the world frame and time stamps of messages;
- :mod:`~potgame_shared.ros.interrupt`: Ctrl-C ends a node once, cleanly (a
  second SIGINT during shutdown is ignored);
- :mod:`~potgame_shared.ros.highlevel`: Crazyswarm2's high-level commander
  services (takeoff, land, go_to, notify_setpoints_stop), client and server;
- :mod:`~potgame_shared.ros.recorder`: record every topic into an MCAP file.
"""
