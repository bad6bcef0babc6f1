"""What the ``altitude_design`` subcommands share: design options, the summary, the response plot."""

from __future__ import annotations

import math

import numpy as np

from ... import design
from ...analysis import jsonio
from ...metrics import DISSERTATION_WINDOW

METRIC_KEYS = ('overshoot_percent', 'peak_time', 'rise_time', 'settling_time', 'steady_state_error', 'control_rms')


def poles_json(poles) -> list[list[float]]:
    """Poles as [re, im] pairs (JSON)."""
    return [[float(np.real(p)), float(np.imag(p))] for p in poles]


def print_summary(title, K, poles, metrics, extra=()):
    print(title)
    print(f'  K = [{", ".join(f"{k:.4f}" for k in K)}]')
    print('  closed-loop poles: ' + ', '.join(f'{complex(p):.4f}' for p in poles))
    for line in extra:
        print('  ' + line)
    for key in METRIC_KEYS:
        value = metrics[key]
        print(f'  {key:<20} {value:.6g}' if value is not None and math.isfinite(value) else f'  {key:<20} NaN')


def plot_response(path, t, y, u, v, setpoint, title, u_label):
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    axes[0].plot(t, y, label='altitude')
    axes[0].plot(t, np.broadcast_to(setpoint, np.shape(t)), '--', label='setpoint')
    axes[0].set_ylabel('z [m]')
    axes[0].legend(loc='lower right')
    axes[0].set_title(title)
    axes[1].plot(t, u)
    axes[1].set_ylabel(u_label)
    axes[2].plot(t, v)
    axes[2].set_ylabel('vertical speed [m/s]')
    axes[2].set_xlabel('t [s]')
    for ax in axes:
        ax.grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def input_label(plant):
    return 'Δω [rad/s]' if plant == 'white_box' else 'vertical-speed command [m/s]'


def linear_design_output(args, K, title, extra_json):
    plant = design.plant_model(args.plant)
    poles = design.closed_loop_poles(plant, K)
    metrics, t, y, u, v = design.design_step_response(plant, K, duration=args.duration, setpoint=args.setpoint)
    result = {
        'plant': args.plant,
        'K': [float(k) for k in K],
        'closed_loop_poles': poles_json(poles),
        **{k: metrics[k] for k in METRIC_KEYS},
        'peak_value': metrics['peak_value'],
        'window': args.duration,
        'sample_time': 0.065,
        **extra_json,
    }
    if args.plot:
        plot_response(args.plot, t, y, u, v, args.setpoint, title, input_label(args.plant))
        result['plot'] = args.plot
    if args.json:
        print(jsonio.dumps((result)))
    else:
        print_summary(title, K, poles, metrics)
    return 0


def feedback_gains(ctl):
    """(K_p, K_v) of the fixed-gain part on (z, ż), for the delay-free closed-loop poles."""
    kind = ctl.kind
    if kind == 'p':
        return ctl.kp, 0.0
    if kind in ('pv', 'lqr', 'pv_mrac', 'piv', 'l1'):
        return ctl.kp, ctl.kv
    if kind in ('pd', 'pd_mrac'):
        return ctl.kp, ctl.kd
    return 0.0, 0.0


def add_design_options(p, plant_default='white_box'):
    """--plant, --duration, --setpoint, --json and --plot of the design subcommands."""
    p.add_argument('--plant', choices=design.PLANTS, default=plant_default, help='design/simulation model')
    p.add_argument('--duration', type=float, default=DISSERTATION_WINDOW, help='simulated time [s]')
    p.add_argument('--setpoint', type=float, default=1.0, help='step height [m]')
    p.add_argument('--json', action='store_true', help='one JSON object on stdout')
    p.add_argument('--plot', metavar='FILE.png', help='save altitude / control input / vertical speed plot')
