"""The incident recorder's pure parts: the ring buffer, the window around a stop, the bag and
its name, the disk bound. No ROS imports (the node is nodes/incident_recorder.py)."""
