"""The ROS 2 typestore: rosbags' ROS 2 Humble types plus gazebo_msgs (not in rosbags).

gazebo_msgs/msg/ContactState and ContactsState are registered from their .msg
definitions (gazebo_ros_pkgs, ROS 2), as Gazebo's bumper plugin publishes them.
"""

from __future__ import annotations

from functools import lru_cache

CONTACT_STATE_MSG = """\
string info
string collision1_name
string collision2_name
geometry_msgs/Wrench[] wrenches
geometry_msgs/Wrench total_wrench
geometry_msgs/Vector3[] contact_positions
geometry_msgs/Vector3[] contact_normals
float64[] depths
"""

CONTACTS_STATE_MSG = """\
std_msgs/Header header
gazebo_msgs/ContactState[] states
"""

ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_COV_STAMPED = "geometry_msgs/msg/PoseWithCovarianceStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
CONTACTS_STATE = "gazebo_msgs/msg/ContactsState"
FLOAT64_ARRAY = "std_msgs/msg/Float64MultiArray"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
STRING = "std_msgs/msg/String"

#: Message types each map entry accepts (read from the bag, never from the map).
POSE_TYPES = (ODOMETRY, POSE_STAMPED, POSE_COV_STAMPED, TF_MESSAGE)
CONTACT_TYPES = (CONTACTS_STATE,)
COMMAND_TYPES = (FLOAT64_ARRAY, TWIST, TWIST_STAMPED)


@lru_cache(maxsize=1)
def typestore():
    """rosbags' ROS 2 Humble typestore with gazebo_msgs' contact messages registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    types.update(get_types_from_msg(CONTACT_STATE_MSG, "gazebo_msgs/msg/ContactState"))
    types.update(get_types_from_msg(CONTACTS_STATE_MSG, CONTACTS_STATE))
    store.register(types)
    return store
