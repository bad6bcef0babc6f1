"""``altitude_analyze report``: the verdicts against the dissertation, figures and Markdown."""

from __future__ import annotations

from ...analysis import jsonio
from ..common import add_output_options


def cmd_report(args):
    from ...analysis import report

    verdicts = report.run(args.out_dir, args.sections.split(',') if args.sections else report.SECTIONS)
    md = report.markdown(verdicts)
    if args.markdown:
        with open(args.markdown, 'w', encoding='utf-8') as fh:
            fh.write(md)
    if args.json:
        print(jsonio.dumps({'verdicts': verdicts, 'markdown': args.markdown, 'out_dir': args.out_dir}))
    else:
        print(md)


def add_parser(sub) -> None:
    """Register ``report``."""
    rep = sub.add_parser('report', help='regenerate the verdicts against the dissertation')
    rep.add_argument('--out-dir', required=True, help='directory for the figures')
    rep.add_argument('--markdown', help='write the verdict list (docs/analysis_verdicts.md)')
    rep.add_argument('--sections', help='comma-separated subset of lambert,simulation,roots,radius,uncertainty,sysid')
    add_output_options(rep, plot=False)
    rep.set_defaults(func=cmd_report)
