# Source this file (bash) to run potgame's nodes by hand in this checkout:
#
#   source scripts/ros_env.sh
#   install/potgame/lib/potgame/planner_node --ros-args --params-file FILE
#
# It activates .venv (python, colcon, potgame on PATH), sources
# install/setup.bash (AMENT_PREFIX_PATH, PYTHONPATH: what `ros2 run` would
# have) and limits DDS to this machine.  ROS_DOMAIN_ID is kept if already
# set, otherwise one is derived from this shell's PID (1..101).
# Run scripts/setup.sh (make setup) once before.

_potgame_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$_potgame_root/.venv/bin/activate" ] \
    || [ ! -f "$_potgame_root/install/setup.bash" ]; then
    echo "[ros_env] run $_potgame_root/scripts/setup.sh first" >&2
else
    # shellcheck disable=SC1091
    source "$_potgame_root/.venv/bin/activate"
    # shellcheck disable=SC1091
    source "$_potgame_root/install/setup.bash"
    export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 101 + 1 ))}"
    unset ROS_STATIC_PEERS
    echo "[ros_env] potgame env ready: ROS_DOMAIN_ID=$ROS_DOMAIN_ID, discovery LOCALHOST"
fi
unset _potgame_root
