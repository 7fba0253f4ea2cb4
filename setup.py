"""ament_python package: `colcon build` installs the ROS layout (lib/eneat_ros/<exe>,
share/eneat_ros/...); `pip install` gives the plain-Python `eneat` command."""
from glob import glob

from setuptools import find_packages, setup

package_name = "eneat_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools", "numpy", "numba", "PyYAML"],
    zip_safe=True,
    maintainer="eneat_ros engineers",
    maintainer_email="eng@eneat-ros.dev",
    description="eNEAT neuroevolution of Walker2d controllers as a ROS 2 service",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "eneat = eneat_ros.cli:main",
            "evolver = eneat_ros.nodes.evolver:main",
            "simulator = eneat_ros.nodes.simulator:main",
            "controller = eneat_ros.nodes.controller:main",
        ],
    },
)
