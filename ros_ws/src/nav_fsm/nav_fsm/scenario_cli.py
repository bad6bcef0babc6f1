"""``nav_scenario SCENARIO.yaml [--json] [--plot FILE.png]``: run a scenario without ROS."""

from __future__ import annotations

import argparse
import json
import sys


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if '--batch' in argv:   # the delay study over random worlds (nav_fsm.delay_study, on Dask)
        from .delay_study import main as batch_main
        return batch_main(argv)
    parser = argparse.ArgumentParser(prog='nav_scenario', description=__doc__.split(':', 1)[1].strip())
    parser.add_argument('scenario', help='scenario file (a quad_sim world file plus start, goal, gains, time_limit)')
    parser.add_argument('--json', action='store_true', help='print one JSON object with the metrics')
    parser.add_argument('--plot', metavar='FILE.png', help='save a plot of the world, path and sensor hits')
    parser.add_argument('--robot-config', metavar='YAML', help='robot parameter file (default: x80sv.yaml)')
    parser.add_argument('--actuator-delay', type=float, default=0.0, help='actuator transport delay [s]')
    parser.add_argument('--sensor-delay', type=float, default=0.0, help='sensor transport delay [s]')
    parser.add_argument('--control-period', type=float, default=0.05, help='navigator period [s]')
    args = parser.parse_args(argv)

    from quad_sim.robot_config import load_robot_config

    from .scenario import Scenario, run_scenario
    try:
        scenario = Scenario.load(args.scenario)
        config = load_robot_config(args.robot_config)
        if not args.control_period > 0:
            raise ValueError('--control-period must be positive')
        result = run_scenario(scenario, config, control_period=args.control_period,
                              actuator_delay=args.actuator_delay, sensor_delay=args.sensor_delay,
                              record=bool(args.plot))
    except (OSError, ValueError) as exc:
        print(f'nav_scenario: error: {exc}', file=sys.stderr)
        return 2
    summary = result.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f'{key:15s} {value}')
    if args.plot:
        from .plotting import plot_run
        plot_run(scenario, result, args.plot, config.footprint_radius)
    return 0


if __name__ == '__main__':
    sys.exit(main())
