"""Accelerometer models (no ROS): what a rig sensor makes of the true acceleration at its point.

* :class:`SensorSpec`: one accelerometer's point, axes and electrical properties.
* :class:`Accelerometer`: true acceleration at a point (stationary frame) -> Butterworth low-pass
  of the sensor's bandwidth (state carried across blocks) -> + white noise (density
  (m/s^2)/sqrt(Hz), seeded) -> x sensitivity (V/(m/s^2); 0 = unity, output in m/s^2).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import scipy.signal as sig

from .errors import Rejected

AXES = "xyz"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class SensorSpec:
    """One accelerometer: ``point`` (:mod:`gear_rig.core.points` name), measured ``axes``
    (subset of "xyz", stationary frame), ``sensitivity`` V/(m/s^2) (0: unity, m/s^2 out),
    ``noise_density`` (m/s^2)/sqrt(Hz) (white, 0: none), ``bandwidth_hz`` (2nd-order Butterworth
    low-pass, 0: none)."""
    name: str
    point: str
    axes: str = "xyz"
    sensitivity: float = 0.0
    noise_density: float = 0.0
    bandwidth_hz: float = 0.0

    def check(self, sample_rate: float) -> None:
        if not _NAME.match(self.name):
            raise Rejected("sensors", self.name, "names like [A-Za-z_][A-Za-z0-9_]*")
        p = f"sensor.{self.name}"
        if not self.axes or any(a not in AXES for a in self.axes) or \
                len(set(self.axes)) != len(self.axes):
            raise Rejected(f"{p}.axes", self.axes, "a non-empty subset of 'xyz', no repeats")
        for key in ("sensitivity", "noise_density", "bandwidth_hz"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v >= 0):
                raise Rejected(f"{p}.{key}", v, ">= 0 (0: off / unity)")
        if self.bandwidth_hz >= 0.5 * sample_rate:
            raise Rejected(f"{p}.bandwidth_hz", self.bandwidth_hz,
                           f"0 or below the Nyquist frequency {0.5 * sample_rate:g} Hz")


class Accelerometer:
    """Sensor model of :class:`SensorSpec` on (n, 3) true accelerations (m/s^2)."""

    def __init__(self, spec: SensorSpec, sample_rate: float, seed: int = 0):
        spec.check(sample_rate)
        self.spec, self.fs = spec, float(sample_rate)
        self.cols = [AXES.index(a) for a in spec.axes]
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.std = spec.noise_density * math.sqrt(0.5 * self.fs)   # m/s^2 per sample
        self.gain = spec.sensitivity if spec.sensitivity > 0 else 1.0
        self.unit = "V" if spec.sensitivity > 0 else "m/s^2"
        self.sos = sig.butter(2, spec.bandwidth_hz, fs=self.fs, output="sos") \
            if spec.bandwidth_hz > 0 else None
        self.zi = None

    def __call__(self, acc: np.ndarray) -> np.ndarray:
        """(n, len(axes)) sensor output (V, or m/s^2 for unity sensitivity)."""
        a = np.asarray(acc, dtype=float)[:, self.cols]
        if self.sos is not None:
            if self.zi is None:                    # start settled at the first value
                self.zi = sig.sosfilt_zi(self.sos)[:, :, None] * a[0][None, None, :]
            a, self.zi = sig.sosfilt(self.sos, a, axis=0, zi=self.zi)
        if self.std > 0:
            a = a + self.std * self.rng.standard_normal(a.shape)
        return self.gain * a

    def to_si(self, out: np.ndarray) -> np.ndarray:
        """Sensor output back to m/s^2 (what the Imu messages carry)."""
        return np.asarray(out) / self.gain
