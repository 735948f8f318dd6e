"""The cell's ROS 2 nodes, one module each (the executables of setup.py): thin rclpy wrappers that convert
messages at their edge and call the plain layers (sim/, control/, vision/, grasp_recognition/,
planning/, learning/); their shared base is pbd_grasp.ros.cell_node (counted publishers, signals, exit
codes). May import every plain layer and ros/, never graph/, bench/, experiments/ or cli/."""
