"""``altitude_analyze sysid``: ARX (3.112) and reduced model (3.116) per bag, with t-intervals."""

from __future__ import annotations

from ...analysis import jsonio
from ..common import add_output_options, emit


def cmd_sysid(args):
    from ...analysis import bags, sysid

    flights = []
    models = []
    series = []
    for path in args.bags:
        rec = bags.read_altitude_bag(path, args.namespace)
        rec.require('command', 'altitude')
        (t_u, u_raw), (t_y, y_raw) = rec.series['command'], rec.series['altitude']
        if args.command_units == 'normalized':  # ardrone_autonomy's cmd_vel: a fraction of control_vz_max
            u_raw = u_raw * args.control_vz_max
        t, u, y = sysid.resample(t_u, u_raw, t_y, y_raw, args.dt)
        arx = sysid.fit_arx(u, y, args.dt)
        red = sysid.fit_reduced(u, y, args.dt, input_delay_samples=args.input_delay_samples)
        models.append(red)
        series.append(
            (
                t,
                y,
                sysid.simulate_reduced(u, red.Kg, red.tau, args.dt, float(y[0]), args.input_delay_samples),
                str(path),
            )
        )
        flights.append(
            {
                'bag': str(path),
                'topics': rec.topics,
                'dropped': rec.dropped,
                'samples': len(t),
                'arx': jsonio.to_jsonable(arx),
                'reduced': jsonio.to_jsonable(red),
                'record': sysid.record_diagnostics(u, y, args.dt),
            }
        )
    out = {'flights': flights, 'dt': args.dt}
    if len(models) >= 2:
        out['summary'] = sysid.summarize_flights(models)
    if args.plot:
        from ...analysis import plots

        t, y, ysim, name = series[0]
        out['plot'] = plots.time_series(
            t,
            {'recorded altitude': y, f'K_g/(τs²+s): K_g={models[0].Kg:.3f}, τ={models[0].tau:.3f}': ysim},
            args.plot,
            f'reduced model (3.116), {name}',
        )
    lines = []
    for f in flights:
        lines += sysid.describe_flight(f['bag'], f['arx'], f['reduced'], f['samples'], args.dt, f['record'])
    if 'summary' in out:
        s = out['summary']
        for k in ('Kg', 'tau'):
            lines.append(
                f"{k}: {s[k]['mean']:.4f} ± {s[k]['half_width']:.4f} (95 %, s = {s[k]['std']:.4f}, N = {s[k]['n']})"
            )
    emit(args, out, lines)


def add_parser(sub) -> None:
    """Register ``sysid``."""
    y = sub.add_parser('sysid', help='ARX (3.112) and reduced model (3.116) per bag, t-intervals')
    y.add_argument('bags', nargs='+')
    y.add_argument('--dt', type=float, default=0.065, help='resampling period [s]')
    y.add_argument('--input-delay-samples', type=int, default=0)
    y.add_argument('--namespace', help='the drone to read when a bag holds several (e.g. /pv)')
    y.add_argument(
        '--command-units',
        choices=('si', 'normalized'),
        default='si',
        help="units of the recorded cmd_vel.linear.z: m/s (si, the drone's cmd_vel_units:=si) or "
        "ardrone_autonomy's fraction of control_vz_max (normalized, the drivers' default) [si]",
    )
    y.add_argument(
        '--control-vz-max',
        type=float,
        default=0.7,
        help='the drone\'s control_vz_max [m/s] that scales a normalized command [0.7]',
    )
    add_output_options(y)
    y.set_defaults(func=cmd_sysid)
