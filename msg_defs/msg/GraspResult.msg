# Outcome of one grasp attempt.
string FORCE_CLOSURE=force_closure
string FAILED=failed
string SIMULATION_ERROR=simulation_error
string DISCARDED_TABLE=discarded_table
string DISCARDED_REACH=discarded_reach
string CANCELED=canceled                 # the client canceled the goal (ExecuteGrasp action)
std_msgs/Header header
string plan_id
string object_name
string barrett_grasp
ApproachVector approach
string outcome                 # one of the constants above
string message                 # human-readable detail
float64 epsilon_l1             # GraspIt! epsilon-L1 quality (0 unless force closure)
float64 volume_l1              # GraspIt! volume-L1 quality
float64 grasp_force            # final total grasp force [N]
float64[] final_joint_angles   # spread, f1, f2, f3 [rad]
Contact[] contacts
float64 sim_time               # simulated time of the episode [s]
float64 wall_time              # wall-clock time of the episode [s]
uint64 timeouts                # lockstep ticks without a command in time (last command held)
