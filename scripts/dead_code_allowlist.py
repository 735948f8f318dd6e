"""Names that `vulture` (the dead-code check of scripts/run_tests.sh) cannot see used: attributes read by
`dataclasses.asdict`, written into a file format, or called by a library. Each line says who uses it."""
# ruff: noqa: F821
# pbd_grasp.graph.demo.DemoReport: printed and written as JSON through dataclasses.asdict (cli/demo.py)
_.recognized_object
_.true_to_pose
_.recognized_grasp
_.grasp_confidence
# pbd_grasp.grasp_recognition.segmentation.Segment: a record of the demonstration's span [s]
_.end_s
# pbd_grasp.bag.salvage: MCAP Statistics and ChunkIndex fields, written into the rebuilt summary
_.schema_count
_.channel_count
_.message_index_length
# pbd_grasp.learning.cluster.dask_setup: the LocalCluster's worker preload hook (called by distributed)
_.dask_setup
# sqlite3.Connection.row_factory, rcl_interfaces ParameterDescriptor.integer_range: set for the library
_.row_factory
_.integer_range
# pbd_grasp.viz.foxglove_server: callbacks of the Foxglove SDK's ServerListener
_.on_subscribe
_.on_unsubscribe
# mujoco.MjSpec option fields set by test/unit/test_models.py; pytest's collection hook (test/conftest.py)
_.cone
_.impratio
_.pytest_collection_modifyitems
# Fields of service responses and messages a node fills for its peers (PlaceHand.Response.hand_pose)
_.hand_pose
# Plug-in classes named only by entry points (setup.py, examples/*/pyproject.toml, test/support/broken_law)
_.PositionLaw
_.NearestNeighbours
_.PadForceLaw
_.ReturnsInf
_.Raises
_.WrongShape
_.TooSlow
