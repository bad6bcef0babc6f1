"""Parrot AR.Drone 2.0 AT-command and navdata protocol, ROS 2 driver node and a drone-side UDP emulator."""
