"""Randomized closed-loop safety campaigns: planner and simulator in lockstep, on Dask.

This package sits above :mod:`potgame_planner` and :mod:`potgame_sim` (it
imports both; neither imports it) and uses no ROS outside its ``ros/``
subpackage (:mod:`potgame_campaign.ros.replay`: ``replay --ros``, one
episode through the ROS nodes):

- :mod:`~potgame_campaign.adapter`: the one module that touches the planner's
  and the simulator's APIs;
- :mod:`~potgame_campaign.lockstep`: one episode, simulator + ROS-free
  receding planner in one process with ``planner_node``'s timing;
- :mod:`~potgame_campaign.paths`, :mod:`~potgame_campaign.families`: scripted
  people (time-stamped paths) and the families of their behaviour;
- :mod:`~potgame_campaign.preset`: the campaign YAML;
- :mod:`~potgame_campaign.episode`: the draws of one episode and its outcome;
- :mod:`~potgame_campaign.stats`, :mod:`~potgame_campaign.report`: Wilson
  intervals, summary, plots;
- :mod:`~potgame_campaign.distributed`: Dask (LocalCluster or a scheduler);
- :mod:`~potgame_campaign.cli`: ``potgame campaign`` (also
  ``python -m potgame_campaign``).
"""
