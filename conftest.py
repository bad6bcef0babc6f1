"""Workspace-wide pytest setup: the launch-style harness in test/ros_harness.py is a plugin for
every test in the workspace (graph tests in test/ and each package's node tests)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / 'test'))

pytest_plugins = ['ros_harness']
