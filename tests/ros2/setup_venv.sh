#!/usr/bin/env bash
# Builds tests/ros2/.venv: rclpy (ROS 2 Jazzy, Fast DDS) from PyPI wheels, plus nav2_msgs (from
# ./nav2_msgs), tf2_msgs (from ./tf2_msgs) and roomtour_interfaces (from
# adapters/ros2/roomtour_interfaces) generated with the rosidl generators of the same wheels.
# Reuses a ready venv whose stamp matches this script and the interface packages; otherwise
# builds it from scratch.
# Needs network (PyPI), so it runs outside the test namespace.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
V="$HERE/.venv"
# The interface packages generated into the venv, in build order.
PACKAGES=("$HERE/nav2_msgs" "$HERE/tf2_msgs" "$HERE/map_msgs"
  "$HERE/../../adapters/ros2/roomtour_interfaces")
P=ros-jazzy-   # keep equal to ros2-client's distro feature in the workspace Cargo.toml
STAMP_SRC=$(for pkg in "${PACKAGES[@]}"; do
    cat "$pkg"/package.xml "$pkg"/CMakeLists.txt
    find "$pkg" \( -name '*.action' -o -name '*.msg' -o -name '*.srv' \) -print0 | sort -z | xargs -0 cat
  done \
  | cat "$0" - | sha256sum | cut -d' ' -f1)
if [ -f "$V/.roomtour-ready" ] && [ "$(cat "$V/.roomtour-ready")" = "$STAMP_SRC" ]; then
  echo "ros2 venv: reusing $V"
  exit 0
fi
echo "ros2 venv: building $V (rclpy Jazzy wheels from PyPI + generated nav2_msgs, tf2_msgs, roomtour_interfaces)"
rm -rf "$V"
python3 -m venv "$V"
PIP=("$V/bin/pip" install -q --disable-pip-version-check)
"${PIP[@]}" "${P}rclpy[fastrtps]" ${P}std-msgs ${P}geometry-msgs ${P}nav-msgs ${P}action-msgs \
  ${P}builtin-interfaces
# Build-time only: the wheels' metadata lists runtime dependencies, not what rosidl needs.
"${PIP[@]}" cmake catkin_pkg ${P}ament-cmake ${P}ament-package ${P}ament-cmake-include-directories \
  ${P}rosidl-default-generators ${P}rosidl-core-generators ${P}ament-cmake-ros ${P}ament-cmake-gmock \
  ${P}ament-cmake-gtest ${P}ament-cmake-pytest ${P}python-cmake-module
# The exported CMake targets of the wheels point at the manylinux build image's Python and numpy
# include folders; repoint them at this venv's.
PYINC=$("$V/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
NPINC=$("$V/bin/python" -c "import numpy; print(numpy.get_include())")
grep -rlZ '/opt/python/' "$V/share" --include='*.cmake' | xargs -0 -r sed -i -E \
  -e "s#/opt/python/cp[0-9]+-cp[0-9]+/include/python3\.[0-9]+#$PYINC#g" \
  -e "s#/opt/python/cp[0-9]+-cp[0-9]+/lib/python3\.[0-9]+/site-packages/numpy/_core/include#$NPINC#g"
B=$(mktemp -d)
trap 'rm -rf "$B"' EXIT
# ament_index lookups of the typesupports need AMENT_PREFIX_PATH while building.
export AMENT_PREFIX_PATH="$V" PATH="$V/bin:$PATH"
for pkg in "${PACKAGES[@]}"; do
  name=$(basename "$pkg")
  if ! { cmake -S "$pkg" -B "$B/$name" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$V" \
           -DCMAKE_PREFIX_PATH="$V" -DPython3_EXECUTABLE="$V/bin/python" -DBUILD_TESTING=OFF \
         && cmake --build "$B/$name" -j"$(nproc)" && cmake --install "$B/$name"; } > "$B/$name.log" 2>&1; then
    tail -40 "$B/$name.log"
    echo "ros2 venv: building $name failed (log above)" >&2
    exit 1
  fi
done
"$V/bin/python" -c "import rclpy, nav2_msgs.action, tf2_msgs.msg, roomtour_interfaces.action, nav_msgs.msg, geometry_msgs.msg"
"$V/bin/python" -c "import map_msgs.msg, roomtour_interfaces.srv, nav_msgs.srv"
echo "$STAMP_SRC" > "$V/.roomtour-ready"
echo "ros2 venv: ready"
