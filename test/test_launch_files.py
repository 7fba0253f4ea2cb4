"""The launch files (run by `ros2 launch` on a ROS install, which CI lacks) at least compile,
start only executables this package installs, and set only parameters the nodes declare."""
import ast
import re

import pytest

from ros_helpers import ROOT

NODES = ROOT / "eneat_ros" / "nodes"


def declared(node):
    return set(re.findall(r'declare\(self, "(\w+)"', (NODES / f"{node}.py").read_text()))


@pytest.mark.parametrize("name", ["train.launch.py", "controller.launch.py"])
def test_launch_file_uses_real_executables_and_parameters(name):
    source = (ROOT / "launch" / name).read_text()
    compile(source, name, "exec")
    executables = set(re.findall(r'executable="(\w+)"', source))
    entry_points = set(re.findall(r'"(\w+) = eneat_ros\.nodes\.\w+:main"',
                                  (ROOT / "setup.py").read_text()))
    assert executables and executables <= entry_points
    known = set().union(*(declared(e) for e in executables))
    tree = ast.parse(source)
    keys = {k.value for d in ast.walk(tree) if isinstance(d, ast.Dict)
            for k in d.keys if isinstance(k, ast.Constant)}
    params = {k for k in keys if not k.startswith("_")}
    args = set(re.findall(r'\("(\w+)", "', source))
    assert params - {"namespace"} <= known | {"namespace"}, params - known
    assert (args - {"namespace"}) <= known | {"namespace"}
