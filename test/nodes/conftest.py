"""ROS test isolation: a random ROS_DOMAIN_ID per run, localhost discovery, logs in a temp dir.

Set at import (before any rclpy context exists) so in-process nodes and child processes agree."""
import os
import random
import tempfile

import pytest

os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 101))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="gear_rig_roslog_"))

rclpy = pytest.importorskip("rclpy")


@pytest.fixture
def ros_context():
    """An rclpy context of its own, shut down afterwards."""
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
