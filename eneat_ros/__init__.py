"""eneat_ros: eNEAT neuroevolution of Walker2d controllers, as a library and a ROS 2 service."""
__version__ = "0.1.0"
