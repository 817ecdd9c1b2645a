"""The 6-DoF flight: JSBSim flies a schedule through the planner's own guidance layer.

``jsbsim_model`` is the JSBSim edge (loads ``aircraft/aether_haps``, trims it, reads and
writes its properties); ``flight`` the flight loop (guidance, wind, solar and battery at
every tick); ``compare`` the distance between a 6-DoF flight and its kinematic replay;
``validation`` both models on one schedule and the verdict.
"""
