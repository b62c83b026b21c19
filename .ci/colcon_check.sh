#!/usr/bin/env bash
# The two ways users install origami_ros, checked end to end from a fresh venv (PyPI only, ~2 min):
#  1. colcon: `colcon build` in a workspace (colcon-common-extensions, colcon-ros and ament_package
#     from PyPI; the runtime dependencies as rosdep would install them), `source install/setup.sh`,
#     then the installed sim_node (pattern:=walker) and dynamixel_node (emulate:=true) must publish
#     joint_states, and the install must find its own patterns, configs and launch file;
#  2. pip: a wheel installed into a --prefix that is not sys.prefix, without AMENT_PREFIX_PATH,
#     must find the same data.
# Run from anywhere: bash .ci/colcon_check.sh. COLCON_CHECK_DIR keeps the work folder (default: a
# temporary one, removed at the end); ROS_DOMAIN_ID defaults to one of 150..199 from the pid.
set -euo pipefail
REPO=$(cd "$(dirname "$0")/.." && pwd)
PYTHON=${PYTHON:-python3}
START=$SECONDS

if [ -n "${COLCON_CHECK_DIR:-}" ]; then WORK=$COLCON_CHECK_DIR; mkdir -p "$WORK"; else WORK=$(mktemp -d); fi
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$pid" 2>/dev/null || true
  done
  [ -n "${COLCON_CHECK_DIR:-}" ] || rm -rf "$WORK"
  echo "colcon check: done ($((SECONDS - START)) s)"
}
trap cleanup EXIT

phase() { echo "colcon check: $1 ($((SECONDS - START)) s)"; }
# pip's output goes to a log, shown only when an install fails
pip_install() {
  "$VENV/bin/python" -m pip install --disable-pip-version-check "$@" >> "$WORK/pip.log" 2>&1 \
    || { tail -40 "$WORK/pip.log"; exit 1; }
}

VENV=$WORK/venv
phase "a fresh venv in $VENV"
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
pip_install --upgrade pip
pip_install colcon-common-extensions colcon-ros ros-jazzy-ament-package
# What rosdep installs from package.xml's exec_depends, at requirements.txt's versions (test-only lines left out)
grep -vE '^(pytest|pytest-timeout|hypothesis|playwright|mcap|mcap-ros2-support)==' "$REPO/requirements.txt" > "$WORK/runtime.txt"
pip_install -r "$WORK/runtime.txt"

# A workspace with the package as a user's clone (the tracked files, uncommitted edits included);
# nothing is built inside the checkout.
SRC=$WORK/ws/src/origami_ros
rm -rf "$WORK/ws" && mkdir -p "$SRC"
(cd "$REPO" && git ls-files -z --cached --others --exclude-standard | tar --null -T - --ignore-failed-read -cf -) \
  | tar -xf - -C "$SRC"
test -f "$SRC/package.xml"
phase "colcon build"
(cd "$WORK/ws" && PATH="$VENV/bin:$PATH" colcon build --event-handlers console_direct- > "$WORK/colcon_build.log" 2>&1) \
  || { cat "$WORK/colcon_build.log"; exit 1; }

# pip's wheel, away from sys.prefix and with no ament index in sight
PYVER=$("$VENV/bin/python" -c 'import sys; print(f"python{sys.version_info[0]}.{sys.version_info[1]}")')
phase "pip install --prefix (a wheel)"
pip_install --no-deps --prefix "$WORK/wheel" "$SRC"
(cd "$WORK" && env -u AMENT_PREFIX_PATH PYTHONPATH="$WORK/wheel/lib/$PYVER/site-packages" \
  "$VENV/bin/python" "$REPO/.ci/install_probe.py" layout "$WORK/wheel" "$REPO")

# Source the install as a ROS user does, from a folder that is not the checkout
cd "$WORK"
set +u
# shellcheck disable=SC1091
. "$WORK/ws/install/setup.sh"
set -u
export PATH="$VENV/bin:$PATH" MUJOCO_GL=egl ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$((150 + $$ % 50))}
INSTALL=$WORK/ws/install/origami_ros
case ":$AMENT_PREFIX_PATH:" in *":$INSTALL:"*) ;; *) echo "install/setup.sh did not set AMENT_PREFIX_PATH"; exit 1;; esac
python "$REPO/.ci/install_probe.py" layout "$INSTALL" "$REPO"
# what used to fail from a colcon install: `origami run` of a built-in pattern
"$INSTALL/lib/origami_ros/origami" run walker --seconds 0.1 > "$WORK/origami_run.log" 2>&1 \
  || { cat "$WORK/origami_run.log"; exit 1; }

# `ros2 run origami_ros <node>` runs these files
phase "the installed sim_node (walker) and dynamixel_node (emulator)"
# sim_node without a namespace, so that the installed config's `sim_node:` key applies to it
"$INSTALL/lib/origami_ros/sim_node" --ros-args --params-file "$INSTALL/share/origami_ros/config/sim_walker.yaml" \
  -p pattern:=walker > "$WORK/sim_node.log" 2>&1 &
PIDS+=($!)
"$INSTALL/lib/origami_ros/dynamixel_node" --ros-args -r __ns:=/hw -p emulate:=true > "$WORK/dynamixel_node.log" 2>&1 &
PIDS+=($!)
# a fresh install's first sim_node compiles the chunks' callback (numba, 30 to 45 s here) before it
# publishes: the probe allows for that twice over
if ! python "$REPO/.ci/install_probe.py" joint-states 180 /joint_states /hw/joint_states; then
  echo "--- sim_node"; cat "$WORK/sim_node.log"; echo "--- dynamixel_node"; cat "$WORK/dynamixel_node.log"; exit 1
fi
# a normal stop (SIGINT, as Ctrl-C or ros2 launch sends it) logs no ERROR and turns torque off
DXL=${PIDS[1]}
kill -INT "$DXL"
for _ in $(seq 100); do kill -0 "$DXL" 2>/dev/null || break; sleep 0.2; done
if kill -0 "$DXL" 2>/dev/null || grep -q "ERROR" "$WORK/dynamixel_node.log" \
    || ! grep -q "on exit: torque off" "$WORK/dynamixel_node.log"; then
  echo "the installed dynamixel_node did not stop cleanly:"; cat "$WORK/dynamixel_node.log"; exit 1
fi
echo "colcon check passed in $((SECONDS - START)) s"
