# Mode of the navigation automaton (topic nav_fsm/mode), TRANSIENT_LOCAL (depth 1): published on
# every change, so a late subscriber receives the current mode.

uint8 IDLE = 0                    # no goal
uint8 GO_TO_GOAL = 1
uint8 AVOID_OBSTACLE = 2          # blended avoid-obstacle and go-to-goal
uint8 FOLLOW_WALL_CW = 3
uint8 FOLLOW_WALL_CCW = 4
uint8 ALIGN_HEADING = 5           # at the goal position, turning to the goal heading
uint8 AT_GOAL = 6
uint8 STOPPED = 7                 # data timeout or fault
uint8 UNREACHABLE = 8             # the goal was diagnosed unreachable; only a new goal leaves it

std_msgs/Header header
uint8 mode                        # one of the constants above
string label                      # the mode's name in lower case, e.g. "follow_wall_cw"
string reason                     # why the automaton entered this mode (may be empty)
