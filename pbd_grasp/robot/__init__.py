"""The robot cell's physical facts: the bounds of every value and the checks at every edge (limits), the
GraspIt!-style grasp quality measures (quality) and the simulator's settings as plain data
(sim_settings). Plain Python without MuJoCo; may import only the vocabulary."""
