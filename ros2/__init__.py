"""ros2: analyse, replay and check ROS 2 bags climb did not record, and export ours.

    climb analyze my_bag/ --ros2-map my_robot.toml --out data/real
    climb replay my_bag/ --ros2-map my_robot.toml --save run.rrd
    climb doctor my_bag/
    climb export data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap --ros2 data/bags/fa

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

Public API (imported on first use): `BagMap`, `load_map`, `bag_info`, `is_bag`,
`analyze_bags`, `load_bag`, `export_recording`, `export_paths`.
"""

from typing import TYPE_CHECKING

from climb.lazy import lazy_exports

_HOME = {
    "BagMap": "climb.ros2.bagmap",
    "load_map": "climb.ros2.bagmap",
    "bag_info": "climb.ros2.bag",
    "is_bag": "climb.ros2.bag",
    "analyze_bags": "climb.ros2.analysis",
    "load_bag": "climb.ros2.analysis",
    "export_recording": "climb.ros2.export",
    "export_paths": "climb.ros2.export",
}
__all__ = ["BagMap", "analyze_bags", "bag_info", "export_paths", "export_recording", "is_bag",
           "load_bag", "load_map"]
if TYPE_CHECKING:  # the checker sees the names themselves, so a misspelt one fails lint
    from climb.ros2.analysis import analyze_bags, load_bag
    from climb.ros2.bag import bag_info, is_bag
    from climb.ros2.bagmap import BagMap, load_map
    from climb.ros2.export import export_paths, export_recording
else:
    __getattr__, __dir__ = lazy_exports(__name__, _HOME)
