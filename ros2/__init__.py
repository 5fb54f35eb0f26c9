"""ROS 2 bags: analyse, replay and check bags climb did not record, and export ours.

    climb analyze my_bag/ --ros2-map my_robot.toml --out data/real
    climb replay my_bag/ --ros2-map my_robot.toml --save run.rrd
    climb doctor my_bag/
    climb export data/samples/fa_y-0.1425_s1_2cdfb0bbb40b.mcap --ros2 out_bag/

Modules (docs/ros2.md):

- `climb.ros2.msgdefs`: the typestore (ROS 2 Humble's types plus gazebo_msgs, registered
  from their .msg definitions);
- `climb.ros2.bagmap`: the map file (`BagMap`, loaded from TOML and checked against a bag);
- `climb.ros2.bag`: opening a rosbag2 folder or a bare .mcap ROS 2 bag (`open_bag`,
  `BagInfo`), the only module that reads bags;
- `climb.ros2.convert`: decoded poses/contacts/commands -> the same in-memory recording
  (`climb.trialfile.TrialRecording`) that climb's own reader returns (pure);
- `climb.ros2.analysis`: bag + map -> analysis row, replay data, doctor text;
- `climb.ros2.export`: one of our recordings -> a rosbag2 folder (MCAP, CDR) and its map.
"""
