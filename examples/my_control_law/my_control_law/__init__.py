"""Per-finger pad-force control: each finger closes with a constant torque until its pad touches, then
drives its own pad force to pad_force_n by a proportional torque; the spread holds the preshape's.
Unlike the hybrid law (one closure force of all pads together) every pad gets the same force."""
import numpy as np

from pbd_grasp.control.law import Setpoints
from pbd_grasp.parameters import Parameter
from pbd_grasp.vocabulary import CLOSING, HOLDING

PARAMETERS = (
    Parameter("pad_force_n", 2.0, "force set-point of every pad", "N", 0.0, 20.0),
    Parameter("force_gain", 0.03, "torque per newton of pad-force error", "N m/N", 0.0, 10.0),
    Parameter("close_torque_nm", 0.3, "finger torque before its pad touches", "N m", 0.0, 1.5),
    Parameter("spread_gain", 2.0, "spread torque per radian of error", "N m/rad", 0.0, 100.0),
    Parameter("contact_n", 0.1, "pad force that counts as contact", "N", 0.0, 20.0),
)


class PadForceLaw:
    PARAMETERS = PARAMETERS
    DESCRIPTION = "example: every pad driven to the same force, each finger on its own"

    def __init__(self):
        self.values = {p.name: p.default for p in PARAMETERS}
        self._cmd = np.zeros(4)
        self.reset(Setpoints(spread_rad=0.0))

    def configure(self, values):
        self.values.update(values)

    def reset(self, setpoints):
        self.spread_rad = setpoints.spread_rad
        self.touched = [False, False, False]
        self.phase, self.failure, self.error = CLOSING, "", ()
        self.grasp_force_n, self.contact_time_s = 0.0, None
        self.force_setpoint_n = 3 * self.values["pad_force_n"]

    def update(self, q_rad, tactile_n, time_s):
        v = self.values
        self._cmd[0] = v["spread_gain"] * (self.spread_rad - q_rad[0])
        for i, pad in enumerate(tactile_n):
            self.touched[i] = self.touched[i] or pad >= v["contact_n"]
            if self.touched[i]:
                self._cmd[1 + i] = v["force_gain"] * (v["pad_force_n"] - pad) + v["close_torque_nm"] / 2
            else:
                self._cmd[1 + i] = v["close_torque_nm"]
        self.grasp_force_n = float(np.sum(tactile_n))
        if any(self.touched) and self.contact_time_s is None:
            self.contact_time_s, self.phase = time_s, HOLDING
        return self._cmd
