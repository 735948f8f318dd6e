"""Parameters both 1 kHz nodes (hand_sim, hybrid_controller) declare: real-time scheduling of their
threads (pbd_grasp.lane.realtime)."""
from pbd_grasp.lane import realtime
from pbd_grasp.lane.lockstep import RT_PRIORITY
from pbd_grasp.parameters import Parameter

REALTIME = (
    Parameter("rt_priority", RT_PRIORITY, "SCHED_FIFO priority of the node's threads (the middleware's one above); "
              "0 = normal scheduling. Refused without CAP_SYS_NICE or RLIMIT_RTPRIO: then logged once",
              "", 0, realtime.MAX_PRIORITY - 1),
    Parameter("lock_memory", True, "with rt_priority: lock the process's memory (mlockall), no page faults"),
)
