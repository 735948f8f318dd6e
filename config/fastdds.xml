<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of the cell (env.sh and the launcher set FASTRTPS_DEFAULT_PROFILES_FILE to it).
  Two changes from Fast DDS's defaults.
  1. Participants announce themselves every 1 s instead of every 3 s. With localhost-only discovery
  (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, as the tests run) a new process often does not find one
  that runs already in the first exchange, only at the next periodic announcement: measured, a probe
  process looking for a running node's name, 10 tries each on a quiet machine: with 3 s, 3 of 6 tries
  took 2.1-2.6 s (the others 0.05-0.07 s); with 1 s (this profile) 5 of 10 took 0.55-0.98 s, with
  0.5 s 5 of 10 took 0.43-0.60 s; with multicast discovery all 8 were fast (<= 0.36 s). `pbd-grasp demo` looks 2 s for another cell on its domain before it starts
  its nodes, and a test of that refusal failed in CI when the running hand_sim was found by nobody in
  6 s. The cost: each process sends its announcement to the 32 localhost participant ports once a
  second; `bench loop` quiet, 5 runs with this profile against 4 with 3 s, alternating: lockstep
  ratio median 0.69 both, real-time misses median 0.9 % against 0.65 % (0.5-3.4 % and 0.5-1.6 %:
  within the runs' spread).
  2. Reliable writers announce what they hold every 50 ms instead of
  every 3 s. A sample lost on the way (UDP loopback drops under CPU load) or sent before a reader had
  finished matching the writer is then resent within ~50 ms; with 3 s a topic stalls for seconds
  (seen here: a 100 Hz tracker stream lagging the glove stream by > 0.5 s, a player's whole output
  missing because it exited before the next heartbeat). Measured: a live glove -> classifier test and
  a player test, 2 busy cores: 4/4 passed with this profile, 2/4 without.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="pbd_grasp_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>1</sec>
            <nanosec>0</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <publisher profile_name="pbd_grasp_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </publisher>
</profiles>
