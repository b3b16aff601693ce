# bag_recorder: records topics into a rosbag2 folder (metadata.yaml + MCAP, CDR, ros2msg
# schemas) as `ros2 bag record -s mcap` writes it. Every value here is the node's default;
# all are read-only. See nodes/ros_nodes/bag_recorder/README.md.
#   bag_recorder --ros-args --params-file config/bag_recorder.yaml -p output:=out/my_bag
bag_recorder:
  ros__parameters:
    # topics to record (relative names resolve under the node's namespace); a topic no one
    # publishes (e.g. /tf in the simulated suite) is simply not in the bag
    topics: [joint_trajectory, joint_states, imu, odom, active_policy, leg_faults, diagnostics, /clock, /tf]
    # bag folder; must not exist or be empty. "" = rosbag2_<YYYY_MM_DD-HH_MM_SS> (UTC) in
    # the working directory
    output: ""
    # messages waiting between DDS and the writer thread; when full, new ones are dropped
    # (and counted)
    queue_depth: 10000
    # an MCAP chunk is closed at this size, bytes
    chunk_size_bytes: 1048576
    # a chunk is also written at least this often, s: what a killed (SIGKILL) recorder loses
    flush_period_s: 1.0
    # how often DDS discovery is checked for publishers of the wanted topics, s
    discovery_period_s: 0.2
