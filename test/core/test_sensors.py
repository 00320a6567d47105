"""gear_rig.core.sensors: the accelerometer model (no ROS)."""
import math

import numpy as np
import pytest

from gear_rig.core import sensors
from gear_rig.core.errors import Rejected

FS = 51200.0


def test_sensitivity_and_axes():
    acc = np.arange(30.0).reshape(10, 3)
    a = sensors.Accelerometer(sensors.SensorSpec("s", "pinion.start", axes="zx", sensitivity=0.01), FS)
    out = a(acc)
    assert a.unit == "V" and out.shape == (10, 2)
    np.testing.assert_allclose(out, 0.01 * acc[:, [2, 0]])
    np.testing.assert_allclose(a.to_si(out), acc[:, [2, 0]])
    u = sensors.Accelerometer(sensors.SensorSpec("u", "pinion.start"), FS)
    assert u.unit == "m/s^2"
    np.testing.assert_array_equal(u(acc), acc)


def test_noise_seeded_reproducible_and_scaled():
    spec = sensors.SensorSpec("s", "pinion.start", noise_density=1e-3)
    z = np.zeros((20000, 3))
    a1, a2, a3 = (sensors.Accelerometer(spec, FS, seed=s) for s in (7, 7, 8))
    n1, n2, n3 = a1(z), a2(z), a3(z)
    np.testing.assert_array_equal(n1, n2)
    assert not np.allclose(n1, n3)
    expected = 1e-3 * math.sqrt(FS / 2)              # density x sqrt(bandwidth)
    assert abs(n1.std() / expected - 1) < 0.03
    assert abs(n1.mean()) < 5 * expected / math.sqrt(n1.size)


def test_bandwidth_attenuates_and_carries_state():
    spec = sensors.SensorSpec("s", "pinion.start", axes="y", bandwidth_hz=1000.0)
    t = np.arange(8192) / FS

    def gain(f):
        x = np.zeros((len(t), 3))
        x[:, 1] = np.sin(2 * np.pi * f * t)
        y = sensors.Accelerometer(spec, FS)(x)[4096:, 0]
        return y.std() / x[4096:, 1].std()
    assert abs(gain(100.0) - 1) < 0.01
    assert 0.6 < gain(1000.0) < 0.8                   # -3 dB at the bandwidth
    assert gain(5000.0) < 0.05                         # 2nd order: -28 dB at 5 x
    x = np.random.default_rng(0).standard_normal((1000, 3))
    whole = sensors.Accelerometer(spec, FS)(x)
    a = sensors.Accelerometer(spec, FS)
    np.testing.assert_allclose(np.vstack([a(x[:313]), a(x[313:])]), whole, rtol=1e-12)


def test_sensor_spec_rejections_name_the_field():
    for spec, fld in [(sensors.SensorSpec("s", "p", axes="xq"), "sensor.s.axes"),
                      (sensors.SensorSpec("s", "p", axes="xx"), "sensor.s.axes"),
                      (sensors.SensorSpec("s", "p", noise_density=-1.0), "sensor.s.noise_density"),
                      (sensors.SensorSpec("s", "p", bandwidth_hz=30e3), "sensor.s.bandwidth_hz"),
                      (sensors.SensorSpec("s.t", "p"), "sensors")]:
        with pytest.raises(Rejected) as e:
            spec.check(FS)
        assert e.value.field == fld and fld in str(e.value)


