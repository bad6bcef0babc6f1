"""``./launch``: runs ROS 2 YAML launch files on the PyPI route, where the launch packages are missing.

It reads the files with the strictness of Jazzy's ``launch_yaml`` (:mod:`.document`, table in
:mod:`.schema`), evaluates the subset of actions and substitutions the project's files use
(:mod:`.interpreter`) and supervises the processes as launch does (:mod:`.runner`). The same files
run unchanged with ``ros2 launch`` on a stock Jazzy system.
"""
