"""The README's maps: the P loop against its analytic bounds, the stability-radius ball, PV vs
PV-MRAC over delay × plant gain and delay × payload on the reduced and black-box models, and PIV and
L1 over delay × payload beside them.

    ./tools/with_env .venv/bin/python -m altitude_control.robustness.maps --out-dir docs/robustness [--grid 20]

Writes one PNG per study and ``summary.json`` (every study's summary and the PV / PV-MRAC
comparison) into ``--out-dir``; all studies share one local Dask cluster.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ..analysis import jsonio
from . import boundaries, engine, plotting
from .cli import analytic_summary
from .study import StudySpec, parse_axis


#: integration step [s] of the P / first-order maps, per sampling mode (in the order of their seeds)
FIRST_ORDER_STEP = {'continuous': 0.002, 'sampled': 0.001}


def studies(grid: int, samples: int) -> dict:
    ax = parse_axis
    # P on the first-order plant, continuous and sampled: the analytic boundary's check
    out = {
        f'p_first_order_{sampling}': StudySpec(
            controller='p',
            plant='first_order',
            sampling=sampling,
            step=FIRST_ORDER_STEP[sampling],
            saturation=0.0,
            axes=[ax('delay=0.1:1.0'), ax('kp=0.5:8')],
            samples=samples,
            seed=seed,
        )
        for seed, sampling in enumerate(FIRST_ORDER_STEP, start=1)
    }
    # P on the reduced plant around the nominal point; the ball is a close-up, so that many
    # samples lie inside the radius ball
    for name, gain, time_constant in (
        ('radius', 'plant_gain=0.2:3.0', 'time_constant=0.02:0.6'),
        ('ball', 'plant_gain=0.85:1.05', 'time_constant=0.118:0.143'),
    ):
        out[f'p_reduced_{name}'] = StudySpec(
            controller='p', plant='reduced', axes=[ax(gain), ax(time_constant)], grid=grid, nominal={'delay': 0.37}
        )
    for plant in ('reduced', 'black_box'):
        for name, second in (('gain', 'plant_gain=0.3:3.0'), ('payload', 'payload=0:0.4')):
            # The payload maps also show the two controllers that reject a payload (PIV, L1).
            kinds = ('pv', 'pv_mrac', 'piv', 'l1') if name == 'payload' else ('pv', 'pv_mrac')
            for kind in kinds:
                out[f'{kind}_{plant}_delay_{name}'] = StudySpec(
                    controller=kind, plant=plant, axes=[ax('delay=0:1.0'), ax(second)], grid=grid
                )
    return out


def compare(a, b) -> dict:
    """PV (a) vs PV-MRAC (b) on the same grid: fractions and the points where they differ."""
    sa, sb = (np.asarray(t.column('stable').to_pylist(), bool) for t in (a, b))
    ma, mb = (np.asarray(t.column('meets_spec').to_pylist(), bool) for t in (a, b))
    n = len(sa)

    def verdict(x, y):
        return 'equal' if x == y else ('PV-MRAC larger' if y > x else 'PV-MRAC smaller')

    return {
        'samples': n,
        'pv_stable': int(sa.sum()),
        'pv_mrac_stable': int(sb.sum()),
        'stable_only_pv': int((sa & ~sb).sum()),
        'stable_only_pv_mrac': int((sb & ~sa).sum()),
        'stable_region': verdict(sa.sum(), sb.sum()),
        'pv_meets_spec': int(ma.sum()),
        'pv_mrac_meets_spec': int(mb.sum()),
        'spec_only_pv': int((ma & ~mb).sum()),
        'spec_only_pv_mrac': int((mb & ~ma).sum()),
        'spec_region': verdict(ma.sum(), mb.sum()),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--out-dir', required=True)
    p.add_argument('--grid', type=int, default=20)
    p.add_argument('--samples', type=int, default=400)
    p.add_argument('--workers', type=int)
    p.add_argument('--only', nargs='*', help='study names (default: all); summary.json is updated, not replaced')
    args = p.parse_args(argv)
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary_file = out_dir / 'summary.json'
    summary = json.loads(summary_file.read_text()) if args.only and summary_file.exists() else {}
    tables = {}
    with engine.dask_client(workers=args.workers) as client:
        for name, spec in studies(args.grid, args.samples).items():
            if args.only and name not in args.only:
                continue
            store = engine.MemoryStore()
            t0 = time.perf_counter()
            fig = engine.run_study(spec, store, client=client, progress=False)
            table = tables[name] = store.table()
            values = {a.name: np.asarray(table.column(a.name).to_numpy(), float) for a in spec.axes}
            s = {
                **plotting.region_fractions(table),
                'samples_per_s': fig['samples_per_s'],
                'workers': fig['workers'],
                'wall_s': time.perf_counter() - t0,
                'analytic': analytic_summary(spec, table),
                'stability_radius': boundaries.radius_check(spec, values, table.column('stable').to_pylist()),
            }
            s.update(plotting.plot_map(spec, table, out_dir / f'{name}.png', title=name.replace('_', ' ')))
            summary[name] = s
            print(
                name,
                json.dumps(
                    jsonio.to_jsonable(
                        {
                            k: s[k]
                            for k in ('samples', 'stable_fraction', 'spec_fraction', 'analytic', 'stability_radius')
                        }
                    )
                ),
                flush=True,
            )
    pairs = {
        f'{plant}_delay_{axis}': (f'pv_{plant}_delay_{axis}', f'pv_mrac_{plant}_delay_{axis}')
        for plant in ('reduced', 'black_box')
        for axis in ('gain', 'payload')
    }
    comparison = summary.setdefault('pv_vs_pv_mrac', {})
    comparison.update({k: compare(tables[a], tables[b]) for k, (a, b) in pairs.items() if a in tables and b in tables})
    print(json.dumps(comparison, indent=1))
    summary_file.write_text(jsonio.dumps(summary))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
