"""The rig for ``ros2 launch freefall_rig rig.launch.py`` (a ROS install with launch; the rig's own scripts and
tests start the nodes without it).

Arguments: ``mode`` (realtime | fast | lockstep), ``namespace`` (e.g. /rig_a; empty = the root namespace),
``use_sim_time`` (the monitor on the sim's clock; default: true unless realtime), ``bag_dir`` (where the monitor
records). Example: ``ros2 launch freefall_rig rig.launch.py mode:=fast namespace:=/rig_a bag_dir:=/tmp/bags``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """freefall_monitor, then freefall_sim, in one namespace."""
    mode = LaunchConfiguration("mode")
    namespace = LaunchConfiguration("namespace")
    use_sim_time = LaunchConfiguration("use_sim_time")
    bag_dir = LaunchConfiguration("bag_dir")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "mode", default_value="realtime", choices=["realtime", "fast", "lockstep"], description="stepping"
            ),
            DeclareLaunchArgument("namespace", default_value="", description="namespace of both nodes"),
            DeclareLaunchArgument(
                "use_sim_time",
                default_value=PythonExpression(["'", mode, "' != 'realtime'"]),
                description="the monitor on the sim's /clock (its bag in sim time)",
            ),
            DeclareLaunchArgument("bag_dir", default_value="freefall_bags", description="where the monitor records"),
            Node(
                package="freefall_monitor",
                executable="monitor_node",
                name="freefall_monitor",
                namespace=namespace,
                parameters=[{"bag_dir": bag_dir, "use_sim_time": use_sim_time}],
                remappings=[("/clock", [namespace, "/clock"])],  # this rig's clock, in its namespace
                output="screen",
            ),
            Node(
                package="freefall_sim",
                executable="sim_node",
                name="freefall_sim",
                namespace=namespace,
                parameters=[{"mode": mode, "wait_for_monitor": True}],
                output="screen",
            ),
        ]
    )
