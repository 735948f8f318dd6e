"""Control laws that close the fingers with a constant torque and break at tick `at_tick` of an
episode: NaN, Inf, an exception, a (3,) array, or 5 ms of CPU time per tick."""
import time

import numpy as np

from pbd_grasp.parameters import Parameter
from pbd_grasp.vocabulary import CLOSING


class _Breaks:
    PARAMETERS = (Parameter("at_tick", 812, "episode tick at which the law breaks", "", 0, 1_000_000),)
    DESCRIPTION = "breaks on purpose (tests)"

    def __init__(self):
        self.at_tick = 812
        self.reset(None)

    def configure(self, values):
        self.at_tick = int(values.get("at_tick", self.at_tick))

    def reset(self, setpoints):
        self.k = 0
        self.phase, self.failure, self.error = CLOSING, "", ()
        self.grasp_force_n = self.force_setpoint_n = 0.0
        self.contact_time_s = None

    def update(self, q_rad, tactile_n, time_s):
        self.k += 1
        if self.k - 1 >= self.at_tick:
            return self.broken()
        return np.array([0.0, 0.3, 0.3, 0.3])


class ReturnsNaN(_Breaks):
    def broken(self):
        return np.array([0.0, np.nan, 0.3, 0.3])


class ReturnsInf(_Breaks):
    def broken(self):
        return np.array([0.0, np.inf, 0.3, 0.3])


class Raises(_Breaks):
    def broken(self):
        raise ZeroDivisionError("the user's law divided by zero")


class WrongShape(_Breaks):
    def broken(self):
        return np.array([0.3, 0.3, 0.3])


class TooSlow(_Breaks):
    def broken(self):
        end = time.thread_time() + 0.005
        while time.thread_time() < end:
            pass
        return np.array([0.0, 0.3, 0.3, 0.3])
