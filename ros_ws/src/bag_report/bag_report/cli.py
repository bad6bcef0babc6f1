"""``./run bag_report report BAG [BAG ...] -o DIR``: one self-contained HTML report per bag
(``DIR/<bag name>.html``) and, for several bags, ``DIR/index.html`` linking them. Prints the path
of each report (and of the index); exits 1 with one line per bag that cannot be read."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import render, run_data


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='report', description=__doc__.split('\n\n')[0])
    parser.add_argument('bags', nargs='+', help='rosbag2 bag directories (or .mcap files)')
    parser.add_argument('-o', '--out', required=True, help='output folder (created if missing)')
    parser.add_argument(
        '--world',
        default=None,
        help='world file or shipped world name for the ground robots\' map '
        '(default: the one the simulator logged in the bag)',
    )
    args = parser.parse_args(argv)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f'report: cannot create {out}: {exc.strerror}', file=sys.stderr)
        return 1
    failed, entries = 0, []
    for bag in args.bags:
        try:
            run = run_data.read_run(bag)
        except run_data.BagError as exc:
            print(f'report: {exc}', file=sys.stderr)
            failed += 1
            continue
        try:
            page, figures = render.render(run, args.world)
        except Exception as exc:  # a recording the report does not understand: one line, not a traceback
            print(f'report: {bag}: cannot render the report: {type(exc).__name__}: {exc}', file=sys.stderr)
            failed += 1
            continue
        name = f'{Path(bag).name.removesuffix(".mcap") or "bag"}.html'
        (out / name).write_text(page, encoding='utf-8')
        robots = len(run.drones) + len(run.ground_robots)
        entries.append((name, f'{run.duration:.1f} s, {len(run.topics)} topics, {robots} robot(s), {figures} figures'))
        print(f'report: {out / name}')
    if len(args.bags) > 1 and entries:
        (out / 'index.html').write_text(render.index(entries), encoding='utf-8')
        print(f'index: {out / "index.html"}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
