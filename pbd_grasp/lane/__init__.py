"""The 1 kHz lane between hand_sim and hybrid_controller, free of ROS: the lockstep protocol and its
pacing (lockstep) and real-time scheduling of the lane's processes (realtime). Plain Python; may import
only the vocabulary."""
