"""Driving the ROS graph from outside its nodes: node processes (processes), the one graph client
(client), and the commands built on them: the demo (demo), one grasp (grasp), the replay of a
recorded demonstration (replay) and the lockstep peer of the loop benchmark (loop_peer)."""
