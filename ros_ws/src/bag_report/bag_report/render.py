"""The report as one self-contained HTML page: figures are base64 PNG data URIs, the style is
inline, there is no script and no external URL, so the file opens anywhere (mail, CI artefact)."""
from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import run_data as rd

STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 70em; color: #222; }
h1 { font-size: 1.5em; } h2 { border-bottom: 1px solid #bbb; margin-top: 2em; } h3 { margin-top: 1.5em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
.WARN { background: #fff3cd; } .ERROR, .FATAL { background: #f8d7da; } .STALE { background: #e2e3e5; }
figure { margin: 0.5em 0 1.5em; } figcaption { font-size: 0.85em; color: #555; }
img { max-width: 100%; } .note { color: #555; font-style: italic; }
"""


def _figure(width: float = 9.0, height: float = 3.2) -> Figure:
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Figure) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format='png', dpi=80, bbox_inches='tight')
    return base64.b64encode(buffer.getvalue()).decode('ascii')


def _fmt(value, digits: int = 3, unit: str = '') -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '–'
    return f'{value:.{digits}f}{unit}'


class Page:
    def __init__(self, title: str):
        self.title = title
        self.parts: list[str] = []
        self.toc: list[tuple[str, str]] = []
        self.figures = 0

    def h2(self, text: str) -> None:
        anchor = f's{len(self.toc) + 1}'
        self.toc.append((anchor, text))
        self.parts.append(f'<h2 id="{anchor}">{html.escape(text)}</h2>')

    def h3(self, text: str) -> None:
        self.parts.append(f'<h3>{html.escape(text)}</h3>')

    def p(self, text: str, cls: str = '') -> None:
        self.parts.append(f'<p{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}>{html.escape(text)}</p>')

    def figure(self, fig: Figure, caption: str) -> None:
        self.figures += 1
        self.parts.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{_png(fig)}">'
                          f'<figcaption>Figure {self.figures}: {html.escape(caption)}</figcaption></figure>')

    def table(self, header: list[str], rows: list[list], left: int = 1, row_class=None) -> None:
        head = ''.join(f'<th class="l">{html.escape(h)}</th>' if k < left else f'<th>{html.escape(h)}</th>'
                       for k, h in enumerate(header))
        body = []
        for n, row in enumerate(rows):
            cls = f' class="{row_class[n]}"' if row_class else ''
            cells = ''.join(f'<td class="l">{html.escape(str(c))}</td>' if k < left
                            else f'<td>{html.escape(str(c))}</td>' for k, c in enumerate(row))
            body.append(f'<tr{cls}>{cells}</tr>')
        self.parts.append(f'<table><tr>{head}</tr>{"".join(body)}</table>')

    def html(self) -> str:
        toc = ''.join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in self.toc)
        return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(self.title)}'
                f'</title><style>{STYLE}</style></head><body><h1>{html.escape(self.title)}</h1>'
                f'<ul>{toc}</ul>{"".join(self.parts)}</body></html>\n')


def _events(ax, run: rd.Run, ns: str) -> None:
    for name, colour in (('takeoff', 'tab:green'), ('land', 'tab:red'), ('payload', 'tab:purple')):
        for k, (t, _) in enumerate(run.get(ns, name)):
            ax.axvline(t, color=colour, ls=':', lw=1.2, label=name if k == 0 else None)


def drone_section(page: Page, run: rd.Run, ns: str) -> None:
    page.h2(f'Drone {ns or "/"}')
    t_state, state = rd.state_array(run, ns)
    sonar = [(t, m.range) for t, m in run.get(ns, 'sonar_height') if math.isfinite(m.range)]
    fig = _figure()
    ax = fig.add_subplot()
    if sonar:
        ax.plot(*zip(*sonar), lw=1.2, label='altitude (sonar_height)')
    if len(t_state):
        ax.step(t_state, state[:, rd.STATE['setpoint']], 'k--', where='post', lw=1, label='set-point')
        ax.plot(t_state, state[:, rd.STATE['model_output']], color='tab:orange', lw=1, label='reference model y_m')
    _events(ax, run, ns)
    ax.set_xlabel('time [s]')
    ax.set_ylabel('altitude [m]')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
    page.figure(fig, f'{ns or "/"}: altitude tracking (set-point and reference model from altitude_controller/state)')

    if len(t_state):
        waypoints = rd.waypoint_metrics(t_state, state)
        page.h3('Metrics per waypoint')
        page.p('Each waypoint is one set-point held by the controller. Step metrics are measured from the '
               'set-point change, from the altitude at that moment: overshoot, rise time 10–90 %, settling '
               'time ±2 %, steady-state error y(end) − r; RMS error is over the whole waypoint; control '
               'effort is the RMS of the command u [m/s].')
        rows = []
        for w in waypoints:
            m = w.metrics or {}
            rows.append([w.index, _fmt(w.initial, 2), _fmt(w.setpoint, 2), _fmt(w.start, 1), _fmt(w.end - w.start, 1),
                         _fmt(m.get('overshoot_percent'), 1), _fmt(m.get('rise_time'), 2),
                         _fmt(m.get('settling_time'), 2), _fmt(m.get('steady_state_error'), 3),
                         _fmt(w.rms_error, 3), _fmt(m.get('control_rms'), 3), w.note])
        page.table(['waypoint', 'from [m]', 'set-point [m]', 'start [s]', 'held [s]', 'overshoot [%]', 'rise [s]',
                    'settling [s]', 'ss error [m]', 'RMS error [m]', 'control RMS [m/s]', 'note'], rows)
        fig = _figure(9.0, 4.2)
        ax1, ax2 = fig.subplots(2, 1, sharex=True)
        ax1.plot(t_state, state[:, rd.STATE['control_unsaturated']], lw=1, label='u before saturation')
        ax1.plot(t_state, state[:, rd.STATE['control']], lw=1, label='u (sent)')
        ax1.set_ylabel('command [m/s]')
        ax1.grid(True, alpha=0.3)
        ax1.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
        thetas = state[:, [rd.STATE['theta1'], rd.STATE['theta2']]]
        if np.isfinite(thetas).any():
            ax2.plot(t_state, thetas[:, 0], lw=1, label='θ1')
            ax2.plot(t_state, thetas[:, 1], lw=1, label='θ2')
            ax2.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
        else:
            ax2.text(0.5, 0.5, 'no adaptive gains (fixed-gain controller)', ha='center', va='center',
                     transform=ax2.transAxes)
        ax2.set_ylabel('adaptive gains')
        ax2.set_xlabel('time [s]')
        ax2.grid(True, alpha=0.3)
        page.figure(fig, f'{ns or "/"}: control before and after saturation; MRAC gains θ1, θ2')
        missions = [m.data for _, m in run.get(ns, 'altitude_controller/mission')]
        if missions:
            page.p(f'mission: {" → ".join(dict.fromkeys(missions))}')
    else:
        cmd = [(t, m.linear.z) for t, m in run.get(ns, 'cmd_vel')]
        page.p('no altitude_controller/state recorded: no set-points, so no per-waypoint metrics', 'note')
        if cmd:
            fig = _figure(9.0, 2.4)
            ax = fig.add_subplot()
            ax.step(*zip(*cmd), where='post', lw=1)
            ax.set_xlabel('time [s]')
            ax.set_ylabel('cmd_vel.linear.z [m/s]')
            ax.grid(True, alpha=0.3)
            page.figure(fig, f'{ns or "/"}: vertical-speed command')

    states = [(t, m.data) for t, m in run.get(ns, 'state')]
    battery = [(t, m.percentage) for t, m in run.get(ns, 'battery') if math.isfinite(m.percentage)]
    if states or battery:
        fig = _figure(9.0, 2.6)
        ax1, ax2 = fig.subplots(1, 2)
        if states:
            names = list(dict.fromkeys(s for _, s in states))
            ax1.step([t for t, _ in states] + [run.duration], [names.index(s) for _, s in states]
                     + [names.index(states[-1][1])], where='post')
            ax1.set_yticks(range(len(names)), names)
        ax1.set_xlabel('time [s]')
        ax1.set_title('flight state', fontsize=9)
        ax1.grid(True, alpha=0.3)
        if battery:
            scale = 100.0 if max(b for _, b in battery) <= 1.0 else 1.0
            ax2.plot([t for t, _ in battery], [b * scale for _, b in battery])
        ax2.set_xlabel('time [s]')
        ax2.set_title('battery [%]', fontsize=9)
        ax2.grid(True, alpha=0.3)
        page.figure(fig, f'{ns or "/"}: flight state and battery')


def ground_section(page: Page, run: rd.Run, ns: str, world_name: str | None) -> None:
    from nav_fsm.plotting import MODE_COLOURS
    page.h2(f'Ground robot {ns or "/"}')
    odom = run.get(ns, 'odom')
    world, world_note = rd.load_world(world_name or rd.world_from_log(run))
    t = np.array([s for s, _ in odom])
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in odom]).reshape(-1, 2)
    modes = [(s, m.data) for s, m in run.get(ns, 'nav_fsm/mode')]
    fig = _figure(7.0, 6.0)
    ax = fig.add_subplot()
    if world is not None:
        for polygon in world.obstacles:
            ax.fill(*np.vstack([polygon, polygon[:1]]).T, color='0.7')
        if world.bounds is not None:
            x0, y0, x1, y1 = world.bounds
            ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], 'k-')
    at = rd.mode_at(t, modes)
    seen = set()
    start = 0
    for k in range(1, len(at) + 1):
        if k == len(at) or at[k] != at[start]:
            seg = xy[start:min(k + 1, len(xy))]
            mode = at[start]
            ax.plot(seg[:, 0], seg[:, 1], lw=2, color=MODE_COLOURS.get(mode, 'tab:blue'),
                    label=None if mode in seen else mode)
            seen.add(mode)
            start = k
    goals = run.get(ns, 'goal_pose')
    for k, (_, g) in enumerate(goals):
        ax.plot(g.pose.position.x, g.pose.position.y, '*', color='gold', mec='k', ms=16,
                label='goal' if k == 0 else None, zorder=4)
    if len(xy):
        ax.plot(*xy[0], 'o', color='tab:green', ms=7, label='start', zorder=5)
        ax.plot(*xy[-1], 's', color='tab:red', ms=6, label='end', zorder=5)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize=8)
    page.figure(fig, f'{ns or "/"}: path on the world map, coloured by navigation mode ({world_note})')

    duration, goal_note = rd.time_to_goal(run, ns)
    length = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0
    rows: list[list] = [['time to goal', _fmt(duration, 2, ' s') if duration is not None else goal_note],
            ['path length', _fmt(length, 2, ' m')]]
    if goals and len(xy):
        g = goals[-1][1].pose.position
        rows.append(['final distance to goal', _fmt(math.hypot(g.x - xy[-1, 0], g.y - xy[-1, 1]), 3, ' m')])
    if modes:
        rows.append(['modes', ' → '.join(m for _, m in modes)])
    clear_t, clear_v = rd.status_values(run, ns, 'clearance')
    geometric = np.array([world.clearance(x, y) for x, y in xy]) if world is not None and len(xy) else np.empty(0)
    if len(geometric):
        rows.append(['minimum clearance of the robot centre (world map)', _fmt(float(np.min(geometric)), 3, ' m')])
    finite = clear_v[np.isfinite(clear_v)] if len(clear_v) else clear_v
    if len(finite):
        rows.append(['minimum sensed clearance (nav_fsm)', _fmt(float(np.min(finite)), 3, ' m')])
    collisions = sum(1 for _, m in run.get(ns, 'collision') if m.data)
    rows.append(['collision messages (true)', collisions])
    page.table(['quantity', 'value'], rows, left=2)

    fig = _figure(9.0, 4.2)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    if len(geometric):
        ax1.plot(t, geometric, lw=1, label='robot centre to nearest obstacle (map)')
    if len(clear_v):
        ax1.plot(clear_t, clear_v, lw=1, label='sensed clearance (nav_fsm/status)')
    if not len(geometric) and not len(clear_v):
        ax1.text(0.5, 0.5, 'no world map and no nav_fsm/status: no clearance', ha='center', va='center',
                 transform=ax1.transAxes)
    else:
        ax1.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax1.set_ylabel('clearance [m]')
    ax1.grid(True, alpha=0.3)
    cmd = run.get(ns, 'cmd_vel')
    if cmd:
        twist = [m.twist if hasattr(m, 'twist') else m for _, m in cmd]
        ct = [s for s, _ in cmd]
        ax2.step(ct, [w.linear.x for w in twist], where='post', lw=1, label='v [m/s]')
        ax2.step(ct, [w.angular.z for w in twist], where='post', lw=1, label='ω [rad/s]')
        ax2.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax2.set_xlabel('time [s]')
    ax2.set_ylabel('cmd_vel')
    ax2.grid(True, alpha=0.3)
    page.figure(fig, f'{ns or "/"}: clearance and velocity command')

    ranges = sorted(topic for topic in run.series if topic.startswith(rd.join(ns, '')) and
                    rd.GROUND_RANGE.match(topic.rsplit('/', 1)[-1]))
    ranges = [topic for topic in ranges if any(math.isfinite(m.range) for _, m in run.series[topic])]
    if ranges:
        fig = _figure(9.0, 3.0)
        ax = fig.add_subplot()
        for topic in ranges:
            pts = [(s, m.range) for s, m in run.series[topic] if math.isfinite(m.range)]
            if pts:
                ax.plot(*zip(*pts), lw=0.8, label=topic.rsplit('/', 1)[-1])
        ax.set_xlabel('time [s]')
        ax.set_ylabel('range [m]')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=7, ncol=2)
        page.figure(fig, f'{ns or "/"}: range sensors (finite readings; no return = +inf is left out)')


def graph_section(page: Page, run: rd.Run) -> None:
    page.h2('Graph: topics and rates')
    rows = [[s.topic, s.msgtype, s.count, _fmt(s.rate, 2), _fmt(s.first, 2), _fmt(s.last, 2)]
            for s in sorted(run.topics.values(), key=lambda s: s.topic)]
    page.table(['topic', 'type', 'messages', 'mean rate [Hz]', 'first [s]', 'last [s]'], rows, left=2)
    if run.undecodable:
        page.p('messages that did not decode: ' + ', '.join(f'{t}: {n}' for t, n in run.undecodable.items()))


def findings_section(page: Page, run: rd.Run) -> None:
    page.h2('Diagnostics: warnings and errors')
    counts = rd.diagnostics_counts(run)
    page.p('/diagnostics statuses by level: ' + ', '.join(f'{k} {v}' for k, v in counts.items()))
    findings = rd.diagnostics_findings(run)
    if findings:
        page.table(['status', 'level', 'message', 'count', 'first [s]', 'last [s]'],
                   [[f.source, f.level, f.message, f.count, _fmt(f.first, 2), _fmt(f.last, 2)] for f in findings],
                   left=3, row_class=[f.level for f in findings])
    else:
        page.p('no WARN, ERROR or STALE status in /diagnostics', 'note')
    page.h3('Log warnings and errors (/rosout)')
    logs = rd.log_findings(run)
    if logs:
        page.table(['node', 'level', 'message', 'count', 'first [s]', 'last [s]'],
                   [[f.source, f.level, f.message, f.count, _fmt(f.first, 2), _fmt(f.last, 2)] for f in logs],
                   left=3, row_class=[f.level for f in logs])
    else:
        page.p('no /rosout line from WARN on', 'note')


def render(run: rd.Run, world: str | None = None) -> tuple[str, int]:
    """The report's HTML and its number of figures."""
    page = Page(f'Run report: {Path(run.path).name}')
    total = sum(s.count for s in run.topics.values())
    robots = [f'drone {ns or "/"}' for ns in run.drones] + [f'ground robot {ns or "/"}' for ns in run.ground_robots]
    page.parts.append('<p>' + html.escape(
        f'bag {run.path}: {run.duration:.1f} s, {total} messages on {len(run.topics)} topics; '
        f'robots: {", ".join(robots) if robots else "none found (no sonar_height or odom topic)"}') + '</p>')
    for ns in run.drones:
        drone_section(page, run, ns)
    for ns in run.ground_robots:
        ground_section(page, run, ns, world)
    graph_section(page, run)
    findings_section(page, run)
    return page.html(), page.figures


def index(entries: list[tuple[str, str]]) -> str:
    """An index page linking each (report file name, one-line summary)."""
    items = ''.join(f'<li><a href="{html.escape(name)}">{html.escape(name)}</a>: {html.escape(summary)}</li>'
                    for name, summary in entries)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>Run reports</title>'
            f'<style>{STYLE}</style></head><body><h1>Run reports</h1><ul>{items}</ul></body></html>\n')
