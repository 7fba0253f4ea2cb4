# Read by colcon (colcon-defaults) when it runs in this directory. The repository root is itself a
# package (eneat_ros), and colcon does not look for packages inside a package, so without this a
# plain `colcon build` here would never see msg_defs/ (eneat_interfaces).
build:
  base-paths: [".", "msg_defs"]
list:
  base-paths: [".", "msg_defs"]
test:
  base-paths: [".", "msg_defs"]
