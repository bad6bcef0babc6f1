# The live view: live_view's foxglove_bridge on ws://<address>:<port>, optionally with the simulated
# drone and ground robot of adaptive_nav_bringup, for Foxglove / Lichtblick and the shipped layouts.
#   ros2 launch live_view live_view.launch.yaml drone:=true x80sv:=true
# Then in Foxglove: Open connection -> Foxglove WebSocket -> ws://127.0.0.1:8765, and import a layout
# from share/mcap_bag/layouts.
launch:
- arg: {name: port, default: "8765", description: "TCP port of the WebSocket server (0: any free port)"}
- arg: {name: address, default: 127.0.0.1, description: "address to bind (0.0.0.0: every interface)"}
- arg: {name: use_sim_time, default: "false", description: "true: the simulated drone publishes /clock; the bridge follows it and sends it to clients as server time"}
- arg: {name: drone, default: "false", description: "true: also start drone_sim.launch.yaml (/ardrone)"}
- arg: {name: x80sv, default: "false", description: "true: also start x80sv_sim.launch.yaml (/x80sv)"}
- arg: {name: world, default: office_room, description: "world of the simulated ground robot"}
- arg: {name: controller, default: pv_mrac, description: "altitude control law of the simulated drone"}
- node:
    pkg: live_view
    exec: foxglove_bridge
    name: foxglove_bridge
    output: screen
    param:
    - {name: port, value: "$(var port)", type: int}
    - {name: address, value: "$(var address)", type: str}
    - {name: use_sim_time, value: "$(var use_sim_time)", type: bool}
- include:
    file: "$(find-pkg-share adaptive_nav_bringup)/launch/drone_sim.launch.yaml"
    if: "$(var drone)"
    arg:
    - {name: controller, value: "$(var controller)"}
    - {name: use_sim_time, value: "$(var use_sim_time)"}
- include:
    file: "$(find-pkg-share adaptive_nav_bringup)/launch/x80sv_sim.launch.yaml"
    if: "$(var x80sv)"
    arg:
    - {name: world, value: "$(var world)"}
