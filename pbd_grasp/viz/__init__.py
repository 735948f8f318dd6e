"""Looking at the cell: ROS markers of the MuJoCo scene (markers), their CDR encoding (cdr), an offline
bag of grasps (grasp_bag), a MuJoCo rendering of markers (render), and the plain side of the Foxglove
WebSocket bridge and of a protocol client (foxglove_server, foxglove_client), the paper's figures from
logged data (plots) and what a recorded demonstration shows (demo_outputs). Plain Python: no rclpy;
may import every plain layer (learning/ for offline grasp bags), never experiments/ or the ROS layers."""
