"""The vectors of the compiled sagittal control step: what each slot of the state, the
measurement, the reference sample and the outputs holds (``StepLayout``).

Every vector is a flat array of ``double``, in this order (n = the joints, ankle, knee, hip;
n_c = the primary law's states):

- state x (n_c + 3 + 6 + 3 n + 2 + n): the primary law's state; the Kalman filter's
  [x, x', x''] [m, m/s, m/s^2]; the inhibitor's [filtered ZMP [m], started (0/1), on (0/1),
  samples on, ramp r, level s]; the postural loop's [x_des [m], delta [rad] (n), free (n),
  the previous offset theta_o [rad] (n), has-previous (0/1)]; the primary law's last offset
  theta_o [rad] (n).
- measurement m (3 n + 2): theta_m [rad] (n), theta'_m [rad/s] (n), the EMG estimate y_o
  [N m] (n), the force sensors' ZMP [m], seated (0/1: the seat's contact).
- reference r (3 + 6 n): x_r [m], x'_r [m/s], p_r [m] (the preview reference), theta_ref
  [rad] (n), theta'_ref [rad/s] (n), one motor lag ahead: theta_ref [rad], theta'_ref
  [rad/s], theta''_ref [rad/s^2] (n each), the planned seat force's joint torque [N m] (n).
- outputs: x_next (as x); u: the saturated motor command [N m] (n); flags (n + 2):
  [inhibitor on, saturated per joint (n), fault]; diag (5 + 2 n): [x^ [m], x'^ [m/s],
  x''^ [m/s^2], p^ [m], level s, delta [rad] (n), theta_o [rad] (n)].
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["StepLayout"]


@dataclass(frozen=True, slots=True)
class StepLayout:
    """Sizes and offsets of the step's vectors (module docstring) for n joints and n_c states."""

    n: int
    n_c: int

    @property
    def kalman(self) -> int:
        return self.n_c

    @property
    def inhibitor(self) -> int:
        return self.n_c + 3

    @property
    def posture(self) -> int:
        return self.n_c + 9

    @property
    def offset(self) -> int:
        return self.posture + 3 * self.n + 2

    @property
    def n_state(self) -> int:
        return self.offset + self.n

    @property
    def n_measurement(self) -> int:
        return 3 * self.n + 2

    @property
    def n_reference(self) -> int:
        return 3 + 6 * self.n

    @property
    def n_flags(self) -> int:
        return self.n + 2

    @property
    def n_diag(self) -> int:
        return 5 + 2 * self.n

    def measurement_names(self, joints: tuple[str, ...]) -> tuple[str, ...]:
        return (tuple(f"{j}_angle_rad" for j in joints)
                + tuple(f"{j}_velocity_rad_s" for j in joints)
                + tuple(f"{j}_emg_nm" for j in joints) + ("zmp_x_m", "seated"))

    def reference_names(self, joints: tuple[str, ...]) -> tuple[str, ...]:
        def per(suffix: str) -> tuple[str, ...]:
            return tuple(f"{j}_{suffix}" for j in joints)

        return (("com_ref_x_m", "com_ref_x_m_s", "zmp_ref_x_m") + per("ref_rad")
                + per("ref_rad_s") + per("ahead_rad") + per("ahead_rad_s")
                + per("ahead_rad_s2") + per("seat_nm"))
