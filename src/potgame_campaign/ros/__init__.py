"""The campaign over DDS: one episode through the real ``sim_node`` + ``planner_node``.

The only part of :mod:`potgame_campaign` that needs ROS (it reuses the
demo runner :func:`potgame_planner.ros.demo.run_demo`); see
:mod:`potgame_campaign.ros.replay`.
"""
