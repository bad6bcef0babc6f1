"""Command-line tools of altitude_control (``altitude_analyze``, ``altitude_design``): one module per
subcommand, as ros2cli lays out its verbs, on the shared options and validators of :mod:`.common`.
The library (controllers, filters, design, closed_loop, metrics, analysis) imports nothing from here."""
