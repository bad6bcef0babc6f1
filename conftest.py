"""Workspace-wide pytest setup: the launch-style harness in test/ros_harness.py is a plugin for
every test in the workspace (graph tests in test/ and each package's node tests). pytest.ini's
``pythonpath`` puts test/ and tools/ on the import path (``import ros_harness``, ``import ros2_lite``)."""

pytest_plugins = ['ros_harness']
