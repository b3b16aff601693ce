# The status of an episode worker, which is also its heartbeat: every worker publishes it on
# `/episode_workers` (reliable, transient local, depth 1) ~10 times a second; a trainer
# counts a worker whose status stopped (default 1 s) as dead.
#   ros2 topic echo --qos-durability transient_local --qos-reliability reliable /episode_workers

# Stamp of this heartbeat (the worker's system clock).
std_msgs/Header header
# Unique name of the worker in the pool: its node's fully qualified name.
string name
# Host it runs on (hostname).
string host
# Changes at every start of the worker: requests sent to an earlier instance are lost.
uint64 instance
# Its cpg_rbf_msgs/srv/RunEpisode service (absolute name): requests go to this worker only.
string service
# Episodes it runs at the same time.
uint32 capacity
# Episodes running now.
uint32 busy
# Robot folders it can simulate.
string[] robots
# Heartbeat number, +1 per status.
uint64 sequence
