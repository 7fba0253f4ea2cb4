"""Session-wide set-up for the tests: ROS isolation, and fixtures for ROS tests.

- Before any test: this session gets a ROS_DOMAIN_ID of its own and LOCALHOST discovery
  (ros_helpers.isolate_ros_environment), inherited by every child process.
- `children`: start child processes (ros_helpers.ChildProcesses); all are stopped when the test
  ends, and their output is printed (pytest shows it for a failed test).
- `ros`: rclpy in this process, with its own context and a node (ros_helpers.RosSession).
"""
import os
import re

import pytest

import ros_helpers


def pytest_configure(config):
    ros_helpers.isolate_ros_environment()


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")


@pytest.fixture
def children():
    procs = ros_helpers.ChildProcesses()
    try:
        yield procs
    finally:
        procs.stop_all()
        if procs.children:
            print(procs.report())


@pytest.fixture
def ros(request):
    # A node name is letters, digits and underscores; test ids can hold anything.
    session = ros_helpers.RosSession(node_name=re.sub(r"\W", "_", f"test_{request.node.name}")[:60])
    try:
        yield session
    finally:
        session.close()
