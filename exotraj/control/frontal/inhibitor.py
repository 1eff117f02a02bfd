"""The frontal-plane inhibitor ([0076], [0117]).

In single stance on a passive ankle the failure is a fall over that ankle, and the ZMP cannot
show it early (it cannot leave the foot while the ankle is passive): the inhibitor watches the
COG and the capture point y_c + y_c'/omega against the stance foot's edges. When either comes
within ``INHIBIT_MARGIN_M`` of an edge it freezes compliance: the patient's EMG input to the
free-foot admittance is ignored and its stiffness multiplied by ``STIFFNESS_FACTOR`` (the
offset is pulled back), and the stance ankle's compliance is stiffened: the ankle motor,
passive until then, holds the ankle at its reference with the protocol's ankle stiffness and
viscosity times ``STIFFNESS_FACTOR``. It releases when both are back within
``RELEASE_MARGIN_M`` of the ankle for ``RELEASE_HOLD_S`` (hysteresis: no chattering).

With the passive ankle of the closed loop (``frontal_control``) the hips alone cannot follow
a patient's lean (no such posture balances on a passive ankle), so the inhibitor also watches
the lean the ankle compliance asks for (``lean_limit_rad``), and the caller triggers it
earlier on the COG and capture point (``inhibit_margin_m``: 2 cm in ``frontal_scenarios``);
the stance CoP is not watched there (it only shows the ankle motor's lag at the lift-off).
Measured (seed 0; 1.55 m / 50 kg, 1.75 m / 75 kg, 1.95 m / 110 kg; both exercises): it holds
the erroneous patient in all six runs (active 2.0 s), never fires in the nominal runs, and
fired for 0.06-0.14 s in three disturbed step-machine runs (foot_move_push with seed 2 and
the 3-DOF lift_push for 1.55 m / 50 kg, the 3-DOF lift_push for 1.75 m / 75 kg).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "INHIBIT_MARGIN_M",
    "LEAN_LIMIT_RAD",
    "RELEASE_HOLD_S",
    "RELEASE_MARGIN_M",
    "STIFFNESS_FACTOR",
    "FrontalInhibitor",
]

#: Trigger this close to the foot's edge [m]: 30 % of the 5 cm half width, more than the
#: capture point's excursion in a rejected 10 N m push (about 1-2 cm) from the edge.
INHIBIT_MARGIN_M = 0.015
#: Passive ankle: the largest lean the patient's ankle compliance may ask (``update``) [rad]:
#: 0.01 rad (1 cm of COG off the ankle), 6 times the lean of the patients' EMG tone
#: (0.5 N m / 300 N m/rad); a 0.017 rad lean drove the hips-only loop 0.35 rad off its hip
#: reference (measured).
LEAN_LIMIT_RAD = 0.01
#: Release when the COG and the capture point are this close to the ankle [m].
RELEASE_MARGIN_M = 0.01
#: ... for this long [s].
RELEASE_HOLD_S = 0.5
#: The stiffening of the frozen compliance ([0117]: "temporarily increases the stiffness").
STIFFNESS_FACTOR = 10.0


@dataclass(slots=True)
class FrontalInhibitor:
    """Latching inhibitor; ``update`` once per control period returns whether it is active.

    stance_ankle_y_m: the stance ankle [m]; half_width_m: half the footplate width [m];
    ankle_stiffness_nm_rad / ankle_viscosity_nms_rad: the protocol's stance-ankle compliance;
    inhibit_margin_m: trigger this far inside the foot's edge [m]; lean_limit_rad: the
    lean that triggers (``update``) [rad].
    """

    stance_ankle_y_m: float
    half_width_m: float
    ankle_stiffness_nm_rad: float
    ankle_viscosity_nms_rad: float
    inhibit_margin_m: float = INHIBIT_MARGIN_M
    lean_limit_rad: float = LEAN_LIMIT_RAD
    active: bool = False
    activations_s: list[float] = field(default_factory=list)
    _calm_since: float | None = None

    @property
    def stiffness_factor(self) -> float:
        return STIFFNESS_FACTOR

    @property
    def ankle_gains(self) -> tuple[float, float]:
        return (
            STIFFNESS_FACTOR * self.ankle_stiffness_nm_rad,
            STIFFNESS_FACTOR * self.ankle_viscosity_nms_rad,
        )

    def update(
        self,
        t: float,
        com_y_m: float,
        capture_y_m: float,
        double: bool,
        zmp_y_m: float | None = None,
        lean_rad: float | None = None,
    ) -> bool:
        """``zmp_y_m``: the stance foot's centre of pressure [m], watched as well ([0117]):
        with the ankle motor on, a patient's ankle action moves it first.
        ``lean_rad``: the lean the patient's ankle compliance asks of a passive ankle [rad]
        (made by the hips with the free foot kept, so the COG leaves the ankle: no
        equilibrium): it triggers at ``lean_limit_rad``, before the hips-only loop has to
        follow it."""
        if double:
            self.active, self._calm_since = False, None
            return False
        dev = max(abs(com_y_m - self.stance_ankle_y_m), abs(capture_y_m - self.stance_ankle_y_m))
        if zmp_y_m is not None:
            dev = max(dev, abs(zmp_y_m - self.stance_ankle_y_m))
        leaning = lean_rad is not None and abs(lean_rad) >= self.lean_limit_rad
        if not self.active:
            if dev >= self.half_width_m - self.inhibit_margin_m or leaning:
                self.active = True
                self.activations_s.append(t)
                self._calm_since = None
            return self.active
        if dev <= RELEASE_MARGIN_M:
            if self._calm_since is None:
                self._calm_since = t
            elif t - self._calm_since >= RELEASE_HOLD_S:
                self.active, self._calm_since = False, None
        else:
            self._calm_since = None
        return self.active
