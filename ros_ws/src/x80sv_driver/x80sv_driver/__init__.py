"""Dr Robot X80SV (PMS5005) wire protocol, ROS 2 driver node and a robot-side UDP emulator."""
