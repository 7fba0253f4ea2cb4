"""What scripts/setup.sh leaves behind: the colcon install/ tree in the layout `ros2 run` and
`ros2 launch` rely on, and a venv that works without sourcing anything."""
import configparser
import os
import subprocess
from pathlib import Path

import pytest

from ros_helpers import ROOT

INSTALL = ROOT / "install"
PKG = INSTALL / "eneat_ros"
IFACE = INSTALL / "eneat_interfaces"
VENV = ROOT / ".venv"
EXECUTABLES = ["eneat", "evolver", "simulator", "controller"]
MESSAGES = sorted(p.stem for p in (ROOT / "msg_defs" / "msg").glob("*.msg"))


@pytest.mark.parametrize("name", EXECUTABLES)
def test_executables_where_ros2_run_looks(name):
    """`ros2 run eneat_ros NAME` runs <prefix>/lib/eneat_ros/NAME, with the venv's python."""
    exe = PKG / "lib" / "eneat_ros" / name
    assert exe.is_file() and os.access(exe, os.X_OK), exe
    shebang = exe.read_text().splitlines()[0]
    interpreter = Path(shebang[2:].split()[0])
    assert shebang.startswith("#!") and interpreter.is_file(), shebang
    assert interpreter.resolve().parent == (VENV / "bin").resolve() or \
        interpreter.parent == VENV / "bin", shebang


def test_console_scripts_declared():
    """setup.py's entry points (setup.cfg sends them to lib/eneat_ros, pitfall 7)."""
    from importlib.metadata import distribution
    eps = {ep.name: ep.value for ep in distribution("eneat_ros").entry_points
           if ep.group == "console_scripts"}
    assert eps == {"eneat": "eneat_ros.cli:main",
                   "evolver": "eneat_ros.nodes.evolver:main",
                   "simulator": "eneat_ros.nodes.simulator:main",
                   "controller": "eneat_ros.nodes.controller:main"}
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    assert cfg["develop"]["script_dir"] == "$base/lib/eneat_ros"
    assert cfg["install"]["install_scripts"] == "$base/lib/eneat_ros"


def test_ament_index_and_package_xml():
    assert (PKG / "share/ament_index/resource_index/packages/eneat_ros").is_file()
    assert (PKG / "share/eneat_ros/package.xml").read_text() == \
        (ROOT / "package.xml").read_text()
    assert (IFACE / "share/ament_index/resource_index/packages/eneat_interfaces").is_file()
    assert (IFACE / "share/eneat_interfaces/package.xml").read_text() == \
        (ROOT / "msg_defs/package.xml").read_text()


def test_every_config_and_launch_file_installed():
    """Each config/*.yaml and launch/*.launch.py of the repository is under share/eneat_ros/,
    with the same content (symlink install: the same file)."""
    wanted = sorted(ROOT.glob("config/*.yaml")) + sorted(ROOT.glob("launch/*.launch.py"))
    for src in wanted:
        dst = PKG / "share" / "eneat_ros" / src.parent.name / src.name
        assert dst.is_file(), f"{src.relative_to(ROOT)} is not installed: run scripts/setup.sh"
        assert dst.read_bytes() == src.read_bytes(), dst


def test_no_dangling_symlinks_in_install():
    dangling = [p for p in INSTALL.rglob("*") if p.is_symlink() and not p.exists()]
    assert not dangling, dangling


def test_interfaces_registered():
    """The rosidl_interfaces resource (what `ros2 interface list` reads) names every message."""
    listed = (IFACE / "share/ament_index/resource_index/rosidl_interfaces/eneat_interfaces"
              ).read_text().split()
    assert sorted(p for p in listed if p.endswith(".msg")) == [f"msg/{m}.msg" for m in MESSAGES]
    for m in MESSAGES:
        assert (IFACE / "share/eneat_interfaces/msg" / f"{m}.msg").is_file()


def test_ament_lookup_finds_the_install_tree(monkeypatch):
    """With AMENT_PREFIX_PATH as scripts/env.sh leaves it, an ament index lookup (what ros2 run
    does) resolves eneat_ros to install/eneat_ros, not to the venv."""
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.pathsep.join(
        [str(PKG), str(IFACE), str(VENV)]))
    assert Path(get_package_prefix("eneat_ros")) == PKG
    assert Path(get_package_share_directory("eneat_interfaces")) == IFACE / "share/eneat_interfaces"
    assert Path(get_package_prefix("rclpy")) == VENV


def test_venv_works_without_sourcing():
    """The venv's python alone (no AMENT_PREFIX_PATH, PYTHONPATH or LD_LIBRARY_PATH) imports
    rclpy, the messages (installed into the venv prefix) and eneat_ros, and has `eneat`."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH", "LD_LIBRARY_PATH",
                        "_ROS_WHEELS_BOOTSTRAP_COMPLETE", "VIRTUAL_ENV", "COLCON_PREFIX_PATH")}
    code = ("import rclpy, eneat_ros, eneat_interfaces.msg as m\n"
            "from rclpy.serialization import serialize_message\n"
            f"for name in {MESSAGES!r}:\n"
            "    serialize_message(getattr(m, name)())\n"
            "print(m.__file__)\n"
            "print(eneat_ros.__file__)\n")
    out = subprocess.run([str(VENV / "bin" / "python"), "-c", code], env=env, cwd="/",
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    iface_file, pkg_file = out.stdout.split()
    assert Path(iface_file).is_relative_to(VENV), iface_file
    assert Path(pkg_file) == ROOT / "eneat_ros" / "__init__.py"
    assert (VENV / "bin" / "eneat").is_file()
