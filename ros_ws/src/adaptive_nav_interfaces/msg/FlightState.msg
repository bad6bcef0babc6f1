# Flight state of a drone, published by its driver or simulator on `state` with TRANSIENT_LOCAL
# durability (depth 1), so a late subscriber receives the current state. Published on every
# change of state and on every command received (take-off, land, reset), so that a client can
# wait for the receipt of its command.
# The codes 0-9 are the AR.Drone 2.0 major control states (navdata ctrl_state >> 16), as in
# ardrone_autonomy's Navdata.state; EMERGENCY is the emergency bit of the drone state word.

uint8 UNKNOWN = 0
uint8 INITED = 1
uint8 LANDED = 2
uint8 FLYING = 3
uint8 HOVERING = 4
uint8 TEST = 5
uint8 TAKING_OFF = 6
uint8 GOTO_FIX_POINT = 7
uint8 LANDING = 8
uint8 LOOPING = 9
uint8 EMERGENCY = 10

std_msgs/Header header
uint8 state                       # one of the constants above
string label                      # the state's name in lower case, e.g. "taking_off"

# Command receipt: the last command this node received and how many it has received in all.
string last_command               # "takeoff", "land", "reset" or "" (none yet)
uint32 commands_received
