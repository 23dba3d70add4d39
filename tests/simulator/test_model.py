"""The quadrotor model of eqs. 1-3 and its parameters."""

import math

import numpy as np
import pytest

import sitl
from sitl import _kernel as K
from sitl.model import derivatives, rotor_inputs
from sitl import px4
from sitl.params import FIELD_INDEX

P = sitl.QuadrotorParams()


def test_kernel_indices_match_fields():
    """The compiled kernel reads every parameter from the slot it is packed in."""
    names = {"mass": K.MASS, "gravity": K.GRAV, "arm": K.ARM, "Ix": K.IX, "Iy": K.IY, "Iz": K.IZ, "Jp": K.JP,
             "b": K.B, "d": K.D, "omega_max": K.OMAX, "omega_idle": K.OIDLE, "max_speed": K.VMAX,
             "max_accel": K.AMAX, "brake_accel": K.ABRAKE, "max_tilt_deg": K.TILT, "max_rate_deg": K.RATE,
             "max_yaw_rate_deg": K.YAWRATE, "k_pos": K.KPOS, "k_vel": K.KVEL, "k_att": K.KATT,
             "k_rate": K.KRATE, "stop_speed": K.STOPV, "stop_rate": K.STOPW, "stop_yaw_deg": K.STOPYAW,
             "land_depth": K.LANDDEPTH, "dt": K.DT, "px4_trajectory": K.PX4TRAJ,
             "acc_hor": px4.ACCHOR, "jerk": px4.JERK, "acc_up": px4.ACCUP, "acc_down": px4.ACCDOWN,
             "z_speed_up": px4.ZVUP, "z_speed_down": px4.ZVDOWN, "traj_p": px4.TRAJP,
             "alt_radius": px4.ALTRAD, "takeoff_speed": px4.TKOSPEED, "land_speed": px4.LANDSPEED}
    assert names == FIELD_INDEX
    assert px4.VMAX == K.VMAX


def test_hover_thrust_equals_weight():
    """At omega_hover on all rotors the lift is the weight and nothing accelerates."""
    x = np.zeros(12)
    dx = derivatives(x, [P.omega_hover] * 4, P)
    assert rotor_inputs([P.omega_hover] * 4, P)[0] == pytest.approx(P.mass * P.gravity, rel=1e-12)
    assert np.allclose(dx, 0.0, atol=1e-12)


def test_rotors_off_free_fall():
    """With the rotors stopped the vehicle falls at -g, whatever its attitude."""
    x = np.zeros(12)
    x[6:9] = [0.3, -0.2, 1.0]
    dx = derivatives(x, [0.0] * 4, P)
    assert dx[3:6] == pytest.approx([0.0, 0.0, -P.gravity], abs=1e-12)
    assert dx[9:12] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_yaw_torque_sign():
    """Eq. 2: faster rotors 2 and 4 give u4 > 0 and a positive (counter-clockwise) yaw acceleration."""
    om = P.omega_hover
    u = rotor_inputs([om - 10, om + 10, om - 10, om + 10], P)
    assert u[3] > 0
    assert u[3] == pytest.approx(P.d * 2 * ((om + 10) ** 2 - (om - 10) ** 2))
    dx = derivatives(np.zeros(12), [om - 10, om + 10, om - 10, om + 10], P)
    assert dx[11] == pytest.approx(u[3] / P.Iz) and dx[11] > 0
    assert dx[9] == pytest.approx(0.0) and dx[10] == pytest.approx(0.0)


def test_roll_pitch_torque_signs():
    """u2 = a (L4 - L2) rolls about +x; u3 = a (L3 - L1) pitches about +y."""
    om = P.omega_hover
    roll = derivatives(np.zeros(12), [om, om, om, om + 5], P)
    pitch = derivatives(np.zeros(12), [om, om, om + 5, om], P)
    assert roll[9] > 0 and roll[10] == pytest.approx(0.0)
    assert pitch[10] > 0 and pitch[9] == pytest.approx(0.0)


def test_gyroscopic_term():
    """Eq. 3: with Omega_r > 0 a pitch rate q drives dp/dt by -J_p q Omega_r / I_x."""
    x = np.zeros(12)
    x[10] = 0.5  # q
    om = [500.0, 400.0, 500.0, 400.0]  # Omega_r = 200 rad/s
    dx = derivatives(x, om, P)
    u = rotor_inputs(om, P)
    assert u[4] == pytest.approx(200.0)
    assert dx[9] == pytest.approx(-P.Jp * 0.5 * 200.0 / P.Ix)


def test_tilted_thrust_accelerates_along_body_x():
    """Positive pitch tilts the thrust towards body +x; at yaw 0 (east) that is +x ENU."""
    x = np.zeros(12)
    x[7] = 0.1
    dx = derivatives(x, [P.omega_hover] * 4, P)
    assert dx[3] == pytest.approx(P.gravity * math.sin(0.1))
    assert dx[4] == pytest.approx(0.0, abs=1e-12)


def test_params_yaml_override_and_unknown_key(tmp_path):
    """YAML overrides values; an unknown key is refused naming it."""
    f = tmp_path / "m.yaml"
    f.write_text("mass: 2.5\nk_pos: 0.5\n")
    p = sitl.QuadrotorParams.from_yaml(f)
    assert p.mass == 2.5 and p.k_pos == 0.5 and p.arm == P.arm
    f.write_text("mas: 6.0\n")
    with pytest.raises(sitl.ParamsError, match="mas: unknown parameter"):
        sitl.QuadrotorParams.from_yaml(f)
    with pytest.raises(sitl.ParamsError, match="dt"):
        P.replace(dt=-1.0)
    with pytest.raises(sitl.ParamsError, match="omega_max"):
        P.replace(omega_max=200.0)
