"""The altitude-controller node's parameters (names, defaults, ranges) and the controller they build.

ROS-free so that the defaults are tested in simulation (test_closed_loop_claims.py) and the node
only declares them. Defaults are the dissertation's tuning for the AR.Drone 2.0 with its 0.37 s
loop delay and ±1 m/s vertical-speed command, where the dissertation gives one:

* ``p``: K_p = 1.31 (§3.2.6, §5.5.1);
* ``pv``: K_p = 2.0, K_v = 0.3 with the HPF ξ_f = 1, ω_f = 38 rad/s (§7.4.1, Tables 7.12–7.13);
* ``pv_mrac``: the PV gains above with the conclusion's MRAC part γ = 0.01, reference model
  ω_n = 3.64 rad/s, ξ = 0.93. The conclusion's K_p = 40, K_v = 1.0 do not settle in this
  implementation (a limit cycle of about ±0.3 m with the delay; see reproduce.NOTES and
  test_closed_loop_claims.py), so they are not the default; set ``pv_mrac.kp``/``pv_mrac.kv``
  to try them.

and otherwise chosen here and verified against the same models (the dissertation tuned these
only for its white-box model, in rad/s of rotor speed, which the drone's vertical-speed
interface cannot use, §7.2.4):

* ``pd``: K_p = 2.0, K_d = 0.3 (the PV gains; the derivative of the error also differentiates
  the setpoint through the HPF);
* ``lqr``: K from ``lqr`` on the reduced model (3.116) with Q = diag(4, 1), R = 1 (K ≈ [2.0, 0.58]);
* ``mrac``: θ(0) = (1.31, 1.31) (starts as the P controller above), γ = 0.1;
* ``pd_mrac``: the ``pd`` gains with γ = 0.01;
* ``piv``: K_p = 2.0, K_i = 1.0, K_v = 0.7 and ``l1``: PV baseline K_p = 1.5, K_v = 0.7, filter
  bandwidth 1.0 rad/s, Γ = 50, predictor delay 0.37 s (beyond the dissertation: tuned for the
  0.37 s loop and a payload; margins and design rule in doc/controllers_and_design.md).

The controller classes take their default gains from :data:`PARAMETERS` (one set of defaults).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .controllers import AltitudeController

# This module imports nothing heavy (the control laws and the designs pull in scipy and
# python-control), so that a node's ``--help`` answers at once; they are imported where used.
CONTROLLER_TYPES = ('p', 'pd', 'pv', 'lqr', 'mrac', 'pd_mrac', 'pv_mrac', 'piv', 'l1')

#: name → (default, description, low, high); low/high None = no range (strings, arrays).
PARAMETERS: dict[str, tuple[Any, str, float | None, float | None]] = {
    'controller': ('pv', 'control law: ' + ', '.join(CONTROLLER_TYPES), None, None),
    'sample_time': (0.065, 'controller sample time Ts [s] (AR.Drone 2.0: 0.065)', 0.005, 1.0),
    'output_limit': (1.0, 'saturation of the vertical-speed command |linear.z| [m/s] (§3.2.3.5.4)', 0.05, 5.0),
    'filter.natural_frequency': (38.0, 'HPF natural frequency ω_f [rad/s] of the velocity estimate', 1.0, 1000.0),
    'filter.damping': (1.0, 'HPF damping ξ_f', 0.1, 5.0),
    'reference_model.natural_frequency': (3.64, 'MRAC reference model ω_n [rad/s] (3.98)', 0.1, 50.0),
    'reference_model.damping': (0.93, 'MRAC reference model damping ξ (3.98)', 0.05, 5.0),
    'p.kp': (1.31, 'P: proportional gain K_p [1/s]', 0.0, 100.0),
    'pd.kp': (2.0, 'PD: proportional gain K_p [1/s]', 0.0, 100.0),
    'pd.kd': (0.3, 'PD: derivative gain K_d', 0.0, 10.0),
    'pv.kp': (2.0, 'PV: proportional gain K_p [1/s] (§7.4.1)', 0.0, 100.0),
    'pv.kv': (0.3, 'PV: velocity gain K_v (§7.4.1)', 0.0, 10.0),
    'lqr.q_altitude': (4.0, 'LQR: weight on the altitude error, Q[0,0]', 0.0, 1.0e6),
    'lqr.q_velocity': (1.0, 'LQR: weight on the vertical speed, Q[1,1]', 0.0, 1.0e6),
    'lqr.r': (1.0, 'LQR: weight on the control effort R', 1.0e-6, 1.0e6),
    'lqr.design_model': ('reduced', 'LQR design model: reduced (3.116) or black_box (3.112)', None, None),
    'mrac.gamma': (0.1, 'MRAC: adaptation gain γ (3.105)', 0.0, 1.0e4),
    'mrac.theta1_initial': (1.31, 'MRAC: θ1(0)', -100.0, 100.0),
    'mrac.theta2_initial': (1.31, 'MRAC: θ2(0)', -100.0, 100.0),
    'pd_mrac.kp': (2.0, 'PD-MRAC: K_p', 0.0, 100.0),
    'pd_mrac.kd': (0.3, 'PD-MRAC: K_d', 0.0, 10.0),
    'pd_mrac.gamma': (0.01, 'PD-MRAC: γ', 0.0, 1.0e4),
    'pv_mrac.kp': (2.0, 'PV-MRAC: K_p (the conclusion prints 40, which oscillates here)', 0.0, 100.0),
    'pv_mrac.kv': (0.3, 'PV-MRAC: K_v (the conclusion prints 1.0)', 0.0, 10.0),
    'pv_mrac.gamma': (0.01, 'PV-MRAC: γ (conclusion)', 0.0, 1.0e4),
    'piv.kp': (2.0, 'PIV: proportional gain K_p [1/s]', 0.0, 100.0),
    'piv.ki': (1.0, 'PIV: integral gain K_i [1/s²] on ∫(r − y)', 0.0, 100.0),
    'piv.kv': (0.7, 'PIV: velocity gain K_v', 0.0, 10.0),
    'l1.kp': (1.5, 'L1: baseline K_p of the desired dynamics A_m [1/s]', 0.01, 100.0),
    'l1.kv': (0.7, 'L1: baseline K_v of A_m', 0.0, 10.0),
    'l1.bandwidth': (1.0, 'L1: low-pass filter bandwidth K_g0 k [rad/s] of the control law', 0.01, 100.0),
    'l1.adaptation_gain': (50.0, 'L1: adaptation rate Γ', 0.01, 1.0e5),
    'l1.predictor_delay': (
        0.37,
        'L1: loop delay T_p [s] of the command driving the state predictor '
        '(rounded to samples; 0 = the textbook predictor)',
        0.0,
        2.0,
    ),
    'l1.omega_min': (0.5, 'L1: lower bound of the input-gain estimate ω̂', 0.01, 10.0),
    'l1.omega_max': (1.5, 'L1: upper bound of the input-gain estimate ω̂', 0.01, 10.0),
    'l1.sigma_max': (2.0, 'L1: bound |σ̂| of the matched-disturbance estimate [m/s]', 0.01, 100.0),
}

DEFAULTS = {name: spec[0] for name, spec in PARAMETERS.items()}
LQR_DESIGN_MODELS = ('reduced', 'black_box')


def lqr_gains_from_parameters(p: dict):
    """The LQR gain K of the ``lqr.*`` parameters; raises ValueError for an unknown design model."""
    from . import design

    model = p['lqr.design_model']
    if model not in LQR_DESIGN_MODELS:
        raise ValueError(f'lqr.design_model must be one of {LQR_DESIGN_MODELS}, got {model!r}')
    K, _ = design.lqr_gains(design.plant_model(model), [p['lqr.q_altitude'], p['lqr.q_velocity']], p['lqr.r'])
    return K


def controller_from_parameters(p: dict) -> AltitudeController:
    """The controller the parameter set ``p`` (names of :data:`PARAMETERS`) describes; raises
    ValueError for an unknown controller or an invalid gain."""
    from . import controllers

    p = dict(DEFAULTS, **p)
    kind = p['controller']
    common = dict(
        sample_time=p['sample_time'],
        output_limit=p['output_limit'],
        filter_frequency=p['filter.natural_frequency'],
        filter_damping=p['filter.damping'],
        use_measured_velocity=True,
    )
    reference = dict(natural_frequency=p['reference_model.natural_frequency'], damping=p['reference_model.damping'])
    if kind == 'p':
        return controllers.PController(kp=p['p.kp'], **common)
    if kind == 'pd':
        return controllers.PDController(kp=p['pd.kp'], kd=p['pd.kd'], **common)
    if kind == 'pv':
        return controllers.PVController(kp=p['pv.kp'], kv=p['pv.kv'], **common)
    if kind == 'lqr':
        return controllers.LQRController(gains=lqr_gains_from_parameters(p), **common)
    if kind == 'mrac':
        return controllers.MRACController(
            gamma=p['mrac.gamma'],
            **reference,
            theta_initial=(p['mrac.theta1_initial'], p['mrac.theta2_initial']),
            **common,
        )
    if kind == 'pd_mrac':
        return controllers.PDMRACController(
            kp=p['pd_mrac.kp'], kd=p['pd_mrac.kd'], gamma=p['pd_mrac.gamma'], **reference, **common
        )
    if kind == 'pv_mrac':
        return controllers.PVMRACController(
            kp=p['pv_mrac.kp'], kv=p['pv_mrac.kv'], gamma=p['pv_mrac.gamma'], **reference, **common
        )
    if kind == 'piv':
        return controllers.PIVController(kp=p['piv.kp'], ki=p['piv.ki'], kv=p['piv.kv'], **common)
    if kind == 'l1':
        return controllers.L1Controller(
            kp=p['l1.kp'],
            kv=p['l1.kv'],
            bandwidth=p['l1.bandwidth'],
            adaptation_gain=p['l1.adaptation_gain'],
            omega_bounds=(p['l1.omega_min'], p['l1.omega_max']),
            sigma_max=p['l1.sigma_max'],
            predictor_delay=p['l1.predictor_delay'],
            **common,
        )
    raise ValueError(f'unknown controller {kind!r}; expected one of {", ".join(CONTROLLER_TYPES)}')
