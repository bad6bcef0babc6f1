"""``nav_scenario SCENARIO.yaml [--json] [--plot FILE.png]``: run a scenario without ROS."""

from __future__ import annotations

import argparse
import json
import math
import sys

# Bounds of the timing options: the runner advances the simulator by one control period per
# navigator step, so a period of 1e6 s would be one 10⁸-step simulator call (a hang) and one of
# 1e-9 s 10¹¹ navigator steps; a delay of hours would fill the transport buffers. The X80SV
# navigator runs at 20 Hz (0.05 s); delays of the dissertation's experiments are below a second.
CONTROL_PERIOD_RANGE = (0.001, 1.0)  # s
DELAY_RANGE = (0.0, 10.0)  # s


def bounded_seconds(name: str, low: float, high: float):
    """An argparse type: a finite number of seconds in [low, high] (one clear line otherwise)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number of seconds') from None
        if not (math.isfinite(value) and low <= value <= high):
            raise argparse.ArgumentTypeError(
                f'{name} must be a finite number of seconds in [{low:g}, {high:g}], got {text}'
            )
        return value

    parse.__name__ = name
    return parse


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if '--batch' in argv:  # the delay study over random worlds (nav_fsm.delay_study, on Dask)
        from .delay_study import main as batch_main

        return batch_main(argv)
    parser = argparse.ArgumentParser(prog='nav_scenario', description=__doc__.split(':', 1)[1].strip())
    parser.add_argument('scenario', help='scenario file (a quad_sim world file plus start, goal, gains, time_limit)')
    parser.add_argument('--json', action='store_true', help='print one JSON object with the metrics')
    parser.add_argument('--plot', metavar='FILE.png', help='save a plot of the world, path and sensor hits')
    parser.add_argument('--robot-config', metavar='YAML', help='robot parameter file (default: x80sv.yaml)')
    parser.add_argument(
        '--actuator-delay',
        type=bounded_seconds('--actuator-delay', *DELAY_RANGE),
        default=0.0,
        help='actuator transport delay [s], 0…10',
    )
    parser.add_argument(
        '--sensor-delay',
        type=bounded_seconds('--sensor-delay', *DELAY_RANGE),
        default=0.0,
        help='sensor transport delay [s], 0…10',
    )
    parser.add_argument(
        '--control-period',
        type=bounded_seconds('--control-period', *CONTROL_PERIOD_RANGE),
        default=0.05,
        help='navigator period [s], 0.001…1',
    )
    args = parser.parse_args(argv)

    from robot_common.robot_config import load_robot_config

    from .scenario import Scenario, run_scenario

    try:
        scenario = Scenario.load(args.scenario)
        config = load_robot_config(args.robot_config)
        result = run_scenario(
            scenario,
            config,
            control_period=args.control_period,
            actuator_delay=args.actuator_delay,
            sensor_delay=args.sensor_delay,
            record=bool(args.plot),
        )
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
