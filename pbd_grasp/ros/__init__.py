"""The rclpy layer the nodes and the graph client share: QoS profiles, message conversions, parameter
declaration from the schemas, the 1 kHz lane's message I/O, the nodes' base class (cell_node: counted
publishers, signals, exit codes) and the one door to rclpy's internals.

Everything that imports rclpy lives here, in pbd_grasp.nodes (one module per node) or in
pbd_grasp.graph (driving the graph from outside); the plain packages never import it.
"""
