"""Planning: schedules, the guidance law, the kinematic model and the optimiser.

``guidance`` is the one guidance law, flown by the kinematic model and the 6-DoF flight alike;
``schedule`` the schedules and their file formats; ``trajectory`` the schema of a flown
trajectory and its summary; ``kinematics`` the swarm simulator; ``cost`` the penalised cost;
``pso`` the particle swarm; ``planner`` the optimiser that uses them; ``control`` the command
sources a flight asks every tick (a fixed schedule, the replanner, the operator's rules).
"""
