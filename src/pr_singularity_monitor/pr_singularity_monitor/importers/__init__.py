"""Importers of recordings that are not MCAP (Motive takes, the builders' controller logs) into
rosbag2 MCAP bags that the replay node and `analyze` read. No ROS imports."""
