"""`make demo`: run the node graph scene by scene, record every scene to an MCAP bag under
bags/, print each bag's info, and exit 0 only if every scene did what it should.

Each scene runs on its own ROS domain (localhost discovery only), like a test, so the demo never
talks to other ROS graphs on the network. Scenes are added as the packages grow; see README.
"""

from __future__ import annotations

import abc
import argparse
import datetime
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import ros_harness  # the launch-style process runner shared with the tests (on with_env's PYTHONPATH)

ROOT = Path(__file__).resolve().parent.parent

RUN = str(ROOT / 'run')


class Scene(abc.ABC):
    """One recorded run of part of the graph."""

    name = 'scene'
    description = ''

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.bag = out_dir / self.name

    @abc.abstractmethod
    def run(self, launch: ros_harness.Launcher) -> None:
        """Start the scene's processes and return when the scene is complete."""

    def wait_recorded(self, *topics: str, timeout: float = 30.0) -> None:
        """Block until the recorder subscribes to every topic, so a scene's start is in its bag."""
        for topic in topics:
            self.probe.wait_for_subscriber_node(topic, 'mcap_bag_recorder', timeout)

    def command(self, msg_type, topic: str, node_name: str):
        """A publisher to ``topic``, returned once the node that acts on it has subscribed."""
        publisher = self.probe.publisher(msg_type, topic)
        self.probe.wait_for_subscriber_node(topic, node_name, 30.0)
        return publisher

    def latched(self, msg_type, topic: str):
        """A subscription that also receives the last message of a transient-local publisher
        (only for those: a transient-local subscription does not match a volatile publisher)."""
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        return self.probe.subscribe(
            msg_type,
            topic,
            qos=QoSProfile(
                depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
            ),
        )

    @staticmethod
    def mark(collector) -> int:
        """A position in a collector's messages, for :meth:`wait_after`."""
        return len(collector.snapshot())

    def wait_after(self, collector, mark: int, predicate, timeout: float, what: str):
        """Wait for a message received after ``mark`` that satisfies ``predicate``."""
        self.probe.wait_until(lambda: any(predicate(m) for m in collector.snapshot()[mark:]), timeout, what)
        return next(m for m in collector.snapshot()[mark:] if predicate(m))

    def after(self) -> list[str]:
        """Extra lines to print after the bag's info (plots written, figures measured)."""
        return []


class PublisherScene(Scene):
    name = 'message_types'
    description = 'a publisher of seven message types, recorded with mcap_bag record'

    def run(self, launch):
        pub = launch.run('mcap_bag', 'demo_publisher', params={'rate': 20.0, 'count': 60, 'wait_for_subscribers': 1})
        pub.wait_for_output('ready', timeout=30)
        code = pub.wait_for_exit(timeout=60)
        if code != 0:
            raise RuntimeError(f'demo_publisher exited {code}')


def share(package: str, *parts: str) -> str:
    """A file a package installed under share/ (like $(ros2 pkg prefix)/share/...)."""
    path = ROOT / 'ros_ws' / 'install' / 'share' / package
    return str(path.joinpath(*parts))


X80SV_PARAMS = ['--params-file', share('robot_common', 'config', 'x80sv.yaml')]


def read_bag(bag: Path, topics: list[str]) -> dict[str, list[tuple[float, object]]]:
    """(log time [s], message) per topic, decoded with the independent rosbags library."""
    from rosbags.highlevel import AnyReader

    series: dict[str, list] = {t: [] for t in topics}
    with AnyReader([bag]) as reader:
        connections = [c for c in reader.connections if c.topic in series]
        for connection, stamp, raw in reader.messages(connections=connections):
            series[connection.topic].append((stamp * 1e-9, reader.deserialize(raw, connection.msgtype)))
    return series


def plot_path(
    bag: Path,
    odom_topic: str,
    png: Path,
    title: str,
    world: str | None = None,
    mode_topic: str | None = None,
    goal: tuple | None = None,
    zoom: bool = False,
) -> str:
    """The recorded path over the world, coloured by navigation mode (the colours of
    ``nav_fsm.plotting.MODE_COLOURS``, as in every plot), with start, end and goal marked.
    ``zoom``: limit the axes to the path (and goal) instead of the whole arena."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from nav_fsm.plotting import MODE_COLOURS

    topics = [odom_topic] + ([mode_topic] if mode_topic else [])
    data = read_bag(bag, topics)
    odom = data[odom_topic]
    if not odom:
        raise RuntimeError(f'no {odom_topic} messages in {bag}')
    fig, ax = plt.subplots(figsize=(6, 6))
    if world:
        from quad_sim.world import World

        w = World.load(world)
        for polygon in w.obstacles:
            xs, ys = zip(*(list(polygon) + [polygon[0]]))
            ax.fill(xs, ys, color='0.7')
        if w.bounds is not None:
            x0, y0, x1, y1 = w.bounds
            ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], 'k-')
    times = [t for t, _ in odom]
    xs = [m.pose.pose.position.x for _, m in odom]
    ys = [m.pose.pose.position.y for _, m in odom]
    if mode_topic and data[mode_topic]:
        modes = data[mode_topic]
        seen = set()
        for i in range(len(xs) - 1):
            current = [m.label for t, m in modes if t <= times[i]]
            mode = current[-1] if current else modes[0][1].label
            ax.plot(
                xs[i : i + 2],
                ys[i : i + 2],
                color=MODE_COLOURS.get(mode, 'k'),
                lw=2,
                label=None if mode in seen else mode,
            )
            seen.add(mode)
    else:
        ax.plot(xs, ys, 'C0-', lw=2, label='path')
    if goal is not None:
        ax.plot(goal[0], goal[1], '*', color='gold', mec='k', ms=18, label='goal', zorder=4)
    ax.plot(xs[0], ys[0], 'o', color='tab:green', ms=8, label='start', zorder=5)
    ax.plot(xs[-1], ys[-1], 's', color='tab:red', ms=6, label='end', zorder=5)
    ax.set_aspect('equal')
    if zoom:
        px = xs + ([goal[0]] if goal is not None else [])
        py = ys + ([goal[1]] if goal is not None else [])
        margin = 0.1 * max(max(px) - min(px), max(py) - min(py), 0.5)
        ax.set_xlim(min(px) - margin, max(px) + margin)
        ax.set_ylim(min(py) - margin, max(py) + margin)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_title(title, wrap=True)
    ax.grid(True, alpha=0.3)
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    fig.savefig(png, dpi=100, bbox_inches='tight')
    plt.close(fig)
    return f'plot: {png}  (final pose x={xs[-1]:.3f} m, y={ys[-1]:.3f} m)'


def plot_altitude(
    bag: Path,
    series: list[tuple[str, str]],
    png: Path,
    title: str,
    setpoint_topic: str | None = None,
    event_topics: list[tuple[str, str]] = (),
    event_name: str = 'event',
) -> str:
    """Altitude over time of each (label, sonar_height topic), with the setpoint if recorded
    (``setpoint_topic``: an altitude_controller/state topic, ControllerState ``setpoint``) and a
    vertical line, named ``event_name`` and the labels, at every message of each (label, topic) of
    ``event_topics`` (a payload step)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    topics = [t for _, t in series] + ([setpoint_topic] if setpoint_topic else []) + [t for _, t in event_topics]
    data = read_bag(bag, topics)
    t0 = min((d[0][0] for d in data.values() if d), default=0.0)
    fig, ax = plt.subplots(figsize=(8, 4))
    lines = []
    for label, topic in series:
        points = [(t - t0, m.range) for t, m in data[topic] if abs(m.range) != float('inf')]
        if not points:
            raise RuntimeError(f'no {topic} messages in {bag}')
        ax.plot(*zip(*points), label=label)
        lines.append(f'{label}: max altitude {max(p[1] for p in points):.3f} m, final {points[-1][1]:.3f} m')
    if setpoint_topic and data[setpoint_topic]:
        ax.step(
            [t - t0 for t, _ in data[setpoint_topic]],
            [m.setpoint for _, m in data[setpoint_topic]],
            'k--',
            where='post',
            label='setpoint',
            lw=1,
        )
    events: list[tuple[float, str]] = sorted((t - t0, label) for label, topic in event_topics for t, _ in data[topic])
    merged: list[tuple[float, list[str]]] = []  # events within 0.2 s of each other share one line
    for t, label in events:
        if merged and t - merged[-1][0] < 0.2:
            merged[-1][1].append(label)
        else:
            merged.append((t, [label]))
    for k, (t, labels) in enumerate(merged):
        text = f'{event_name} ({", ".join(labels)}) at t = {t:.2f} s'
        ax.axvline(t, color=f'C{len(series) + k}', ls=':', lw=1.5, label=text)
        lines.append(text)
    ax.set_xlabel('time [s]')
    ax.set_ylabel('altitude [m]')
    ax.set_title(title, wrap=True)
    ax.grid(True)
    ax.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    fig.savefig(png, dpi=100, bbox_inches='tight')
    plt.close(fig)
    return '\n'.join([f'plot: {png}'] + lines)


class FlightScene(Scene):
    name = 'flight'
    description = 'quad_sim_node (AR.Drone 2.0 preset): take-off, climb with cmd_vel.linear.z, hover, land'

    def run(self, launch):
        from geometry_msgs.msg import Twist
        from adaptive_nav_interfaces.msg import FlightState
        from std_msgs.msg import Empty

        sim = launch.run(
            'quad_sim',
            'quad_sim_node',
            ros_args=['-r', '__ns:=/ardrone'],
            params={'actuator_delay': 0.1, 'noise_std': 0.005},
        )
        sim.wait_for_output('ready', timeout=30)
        state = self.latched(FlightState, '/ardrone/state')
        takeoff = self.command(Empty, '/ardrone/takeoff', 'quad_sim')
        land = self.command(Empty, '/ardrone/land', 'quad_sim')
        cmd = self.command(Twist, '/ardrone/cmd_vel', 'quad_sim')
        self.wait_recorded('/ardrone/sonar_height', '/ardrone/state', '/ardrone/takeoff', '/ardrone/cmd_vel')
        mark = self.mark(state)
        takeoff.publish(Empty())
        self.wait_after(state, mark, lambda m: m.label == 'hovering', 20, 'hovering after take-off')
        climb = Twist()
        climb.linear.z = 0.5 / 0.7  # ardrone_autonomy's cmd_vel: a fraction of control_vz_max (0.7 m/s)
        for _ in range(20):  # 2 s at 0.5 m/s
            cmd.publish(climb)
            time.sleep(0.1)
        cmd.publish(Twist())  # all-zero: hover
        time.sleep(3.0)
        mark = self.mark(state)
        land.publish(Empty())
        self.wait_after(state, mark, lambda m: m.label == 'landed', 30, 'landed after land')

    def after(self):
        return [
            plot_altitude(
                self.bag,
                [('sonar_height', '/ardrone/sonar_height')],
                self.out_dir / 'flight.png',
                'quad_sim: take-off, climb, hover, land',
                event_topics=[('takeoff', '/ardrone/takeoff'), ('land', '/ardrone/land')],
                event_name='command',
            )
        ]


class DriveScene(Scene):
    name = 'drive'
    description = 'unicycle_sim_node (X80SV) in an empty arena: a scripted cmd_vel sequence'

    def run(self, launch):
        from geometry_msgs.msg import Twist

        sim = launch.run(
            'quad_sim',
            'unicycle_sim_node',
            ros_args=['-r', '__ns:=/x80sv', *X80SV_PARAMS],
            params={'world': share('quad_sim', 'worlds', 'empty_arena.yaml')},
        )
        sim.wait_for_output('ready', timeout=30)
        cmd = self.command(Twist, '/x80sv/cmd_vel', 'unicycle_sim')
        self.wait_recorded('/x80sv/odom', '/x80sv/cmd_vel')
        for v, w, duration in [(0.3, 0.0, 2.0), (0.0, 1.0, 1.5), (0.25, 0.5, 3.0), (0.0, 0.0, 0.5)]:
            msg = Twist()
            msg.linear.x, msg.angular.z = v, w
            end = time.monotonic() + duration
            while time.monotonic() < end:
                cmd.publish(msg)
                time.sleep(0.05)

    def after(self):
        return [
            plot_path(
                self.bag,
                '/x80sv/odom',
                self.out_dir / 'drive.png',
                'unicycle_sim: scripted drive',
                world=share('quad_sim', 'worlds', 'empty_arena.yaml'),
                zoom=True,
            )
        ]


class NavigationScene(Scene):
    name = 'navigation'
    description = 'nav_fsm_node drives unicycle_sim_node around an obstacle to a goal (office_room)'
    world = 'office_room.yaml'
    goal = (1.0, 1.0, 1.5708)
    plot_title = 'nav_fsm_node + unicycle_sim_node'

    def start_graph(self, launch, world: str):
        """The shipped launch file of the scene's graph: simulator and navigator (a subclass puts a
        driver and an emulator there); returns once every node said it is ready."""
        graph = launch.launch('adaptive_nav_bringup', 'x80sv_sim.launch.yaml', f'world:={world}')
        for label in ('unicycle_sim_node-1', 'nav_fsm_node-1'):
            graph.wait_for_output(ros_harness.ready_line(label), timeout=60)

    def run(self, launch):
        import math
        from adaptive_nav_interfaces.msg import NavMode
        from geometry_msgs.msg import PoseStamped

        self.start_graph(launch, share('quad_sim', 'worlds', self.world))
        modes = self.latched(NavMode, '/x80sv/nav_fsm/mode')
        goal_pub = self.command(PoseStamped, '/x80sv/goal_pose', 'nav_fsm')
        self.wait_recorded('/x80sv/odom', '/x80sv/nav_fsm/mode', '/x80sv/goal_pose', '/x80sv/cmd_vel')
        goal = PoseStamped()
        goal.header.frame_id = 'odom'
        goal.pose.position.x, goal.pose.position.y = self.goal[:2]
        goal.pose.orientation.z = math.sin(self.goal[2] / 2)
        goal.pose.orientation.w = math.cos(self.goal[2] / 2)
        goal_pub.publish(goal)
        modes.wait(1, timeout=120, predicate=lambda m: m.label == 'at_goal')
        self.modes_seen = list(dict.fromkeys(m.label for m in modes.snapshot()))

    def after(self):
        return [
            f'modes: {" -> ".join(self.modes_seen)}',
            plot_path(
                self.bag,
                '/x80sv/odom',
                self.out_dir / f'{self.name}.png',
                self.plot_title,
                world=share('quad_sim', 'worlds', self.world),
                mode_topic='/x80sv/nav_fsm/mode',
                goal=self.goal,
            ),
        ]


class X80svEmulatedScene(NavigationScene):
    name = 'x80sv_emulated'
    description = (
        'nav_fsm_node drives the emulated X80SV through x80sv_driver_node over the PMS5005 '
        'UDP protocol (x80sv_emulator, 5 % datagram loss)'
    )
    plot_title = 'nav_fsm_node + x80sv_driver_node + x80sv_emulator'

    def start_graph(self, launch, world: str):
        port = ros_harness.free_port()
        graph = launch.launch(
            'adaptive_nav_bringup', 'x80sv_emulated.launch.yaml', f'world:={world}', f'robot_port:={port}', 'loss:=0.05'
        )
        graph.wait_for_output(ros_harness.ready_line('x80sv_emulator-1', rf'ready on 127\.0\.0\.1:{port}'), timeout=60)
        for label in ('x80sv_driver_node-1', 'nav_fsm_node-1'):
            graph.wait_for_output(ros_harness.ready_line(label), timeout=60)


def mission_done(msg) -> bool:
    return msg.data.split()[0] in ('done', 'failed')


class AltitudeMissionScene(Scene):
    name = 'altitude_mission'
    description = (
        'altitude_controller flies the dissertation\'s waypoint mission (1 m, 2 m, 1 m, 1.5 m, land) '
        'with PV, PV-MRAC, PIV and L1, four simulated AR.Drones with the 0.37 s loop delay, '
        'and a 100 g payload step at the third waypoint'
    )
    controllers = ('pv', 'pv_mrac', 'piv', 'l1')
    payload_kg = 0.1

    def run(self, launch):
        import re
        from adaptive_nav_interfaces.msg import FlightState
        from std_msgs.msg import Empty, Float64, String

        probe = self.probe
        graphs, states, missions, takeoffs, starts, payloads = [], {}, {}, {}, {}, {}
        for name in self.controllers:  # one drone_sim.launch.yaml per drone, each in its namespace
            ns = f'/{name}'
            graphs.append(
                launch.launch(
                    'adaptive_nav_bringup',
                    'drone_sim.launch.yaml',
                    f'namespace:={name}',
                    f'controller:={name}',
                    'delay:=0.37',
                    'noise:=0.002',
                    'seed:=1',
                    f'frame_prefix:={name}/',
                    label=f'drone_sim {name}',
                )
            )
            states[name] = self.latched(FlightState, f'{ns}/state')
            missions[name] = probe.subscribe(String, f'{ns}/altitude_controller/mission')
        for graph in graphs:
            for label in ('quad_sim_node-1', 'altitude_controller-1'):
                graph.wait_for_output(ros_harness.ready_line(label), timeout=60)
        for name in self.controllers:
            ns = f'/{name}'
            takeoffs[name] = self.command(Empty, f'{ns}/takeoff', 'quad_sim')
            starts[name] = self.command(Empty, f'{ns}/start_mission', 'altitude_controller')
            payloads[name] = self.command(Float64, f'{ns}/payload', 'quad_sim')
            self.wait_recorded(f'/{name}/sonar_height', f'/{name}/cmd_vel', f'/{name}/altitude_controller/state')
        marks = {name: self.mark(states[name]) for name in self.controllers}
        for name in self.controllers:
            takeoffs[name].publish(Empty())
        for name in self.controllers:
            self.wait_after(states[name], marks[name], lambda m: m.label == 'hovering', 30, f'{name} hovering')
            marks[name] = self.mark(states[name])
            starts[name].publish(Empty())
        pending = set(self.controllers)
        deadline = time.monotonic() + 150
        while pending and time.monotonic() < deadline:
            for name in list(pending):
                progress = [m.data for m in missions[name].snapshot()]
                if progress and re.match(r'\w+ 3/', progress[-1]):
                    payloads[name].publish(Float64(data=self.payload_kg))
                    pending.discard(name)
            time.sleep(0.05)
        for name in self.controllers:
            missions[name].wait(1, timeout=150, predicate=mission_done)
            self.wait_after(states[name], marks[name], lambda m: m.label == 'landed', 30, f'{name} landed')
        self.outcomes = {name: missions[name].snapshot()[-1].data for name in self.controllers}

    def payload_errors(self) -> dict[str, list[tuple[float, float]]]:
        """Per controller, (setpoint, mean altitude error r − z over the last 2 s of the dwell) for
        every waypoint from the payload step (waypoint 3) on [m]."""
        import math

        errors = {}
        for name in self.controllers:
            topic = f'/{name}/altitude_controller/state'
            rows = [
                (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.setpoint, m.altitude)
                for _, m in read_bag(self.bag, [topic])[topic]
            ]
            segments, current = [], []
            for row in rows:
                if current and row[1] != current[-1][1]:
                    segments.append(current)
                    current = []
                current.append(row)
            segments.append(current)
            errors[name] = []
            for seg in segments[2:]:  # waypoints 3, 4: after the step
                t_end = seg[-1][0]
                tail = [r - z for t, r, z in seg if t >= t_end - 2.0 and not math.isnan(r)]
                if tail:
                    errors[name].append((seg[0][1], sum(tail) / len(tail)))
        return errors

    def after(self):
        lines = [f'{name}: mission {outcome}' for name, outcome in self.outcomes.items()]
        for name, errs in self.payload_errors().items():
            lines.append(
                f'{name}: after the 100 g step, mean error over the last 2 s of each dwell: '
                + ', '.join(f'{e * 100:+.1f} cm at {r:g} m' for r, e in errs)
            )
        png = self.out_dir / f'{self.name}.png'
        lines.append(
            plot_altitude(
                self.bag,
                [(name, f'/{name}/sonar_height') for name in self.controllers],
                png,
                'waypoint mission, 0.37 s delay, 100 g payload step at waypoint 3',
                setpoint_topic=f'/{self.controllers[0]}/altitude_controller/state',
                event_topics=[(name, f'/{name}/payload') for name in self.controllers],
                event_name=f'{1000 * self.payload_kg:.0f} g payload step',
            )
        )
        return lines


class ArdroneEmulatedScene(Scene):
    name = 'ardrone_emulated'
    description = (
        'altitude_controller (PV) flies the dissertation\'s waypoint mission on the emulated AR.Drone 2.0 '
        'through ardrone_driver_node over AT commands and navdata, with the 0.37 s loop delay '
        '(ardrone_emulator --preset dissertation)'
    )

    def run(self, launch):
        from adaptive_nav_interfaces.msg import FlightState
        from std_msgs.msg import Empty, String

        ports = {name: ros_harness.free_port() for name in ('at_port', 'navdata_port', 'video_port', 'control_port')}
        # the dissertation's 0.37 s loop delay: 0.185 s each way (ardrone_emulator --preset dissertation)
        graph = launch.launch(
            'adaptive_nav_bringup',
            'drone_emulated.launch.yaml',
            'controller:=pv',
            'delay:=0.185',
            'navdata_delay:=0.185',
            *(f'{k}:={v}' for k, v in ports.items()),
        )
        graph.wait_for_output(
            ros_harness.ready_line(
                'ardrone_emulator-1', rf'ready on 127\.0\.0\.1: at={ports["at_port"]} navdata={ports["navdata_port"]}'
            ),
            timeout=60,
        )
        for label in ('ardrone_driver_node-1', 'altitude_controller-1'):
            graph.wait_for_output(ros_harness.ready_line(label), timeout=60)
        probe = self.probe
        state = self.latched(FlightState, '/ardrone/state')
        mission = probe.subscribe(String, '/ardrone/altitude_controller/mission')
        takeoff = self.command(Empty, '/ardrone/takeoff', 'ardrone_driver')
        start = self.command(Empty, '/ardrone/start_mission', 'altitude_controller')
        self.wait_recorded('/ardrone/sonar_height', '/ardrone/cmd_vel', '/ardrone/altitude_controller/state')
        state.wait(1, timeout=30, predicate=lambda m: m.label == 'landed')
        mark = self.mark(state)
        takeoff.publish(Empty())
        self.wait_after(state, mark, lambda m: m.label == 'hovering', 30, 'hovering after take-off')
        mark = self.mark(state)
        start.publish(Empty())
        mission.wait(1, timeout=150, predicate=mission_done)
        self.wait_after(state, mark, lambda m: m.label == 'landed', 30, 'landed after the mission')
        self.outcome = mission.snapshot()[-1].data

    def after(self):
        return [
            f'pv: mission {self.outcome}',
            plot_altitude(
                self.bag,
                [('pv through driver + emulator', '/ardrone/sonar_height')],
                self.out_dir / f'{self.name}.png',
                'altitude_controller → ardrone_driver_node → ardrone_emulator (0.37 s)',
                setpoint_topic='/ardrone/altitude_controller/state',
            ),
        ]


class RobustnessScene(Scene):
    name = 'robustness'
    description = (
        'altitude_analyze robustness: the continuous first-order P loop (3.106) over delay × K_p, '
        '200 samples on a local Dask cluster, mapped against K·T_d < π/2'
    )

    def run(self, launch):
        import json

        self.png = self.out_dir / f'{self.name}.png'
        study = launch.run(
            'altitude_control',
            'altitude_analyze',
            'robustness',
            '--controller',
            'p',
            '--plant',
            'first_order',
            '--sampling',
            'continuous',
            '--step',
            '0.002',
            '--saturation',
            '0',
            '--vary',
            'delay=0.1:1.0',
            '--vary',
            'kp=0.5:8',
            '--samples',
            '200',
            '--seed',
            '1',
            '--out',
            str(self.out_dir / f'{self.name}.parquet'),
            '--plot',
            str(self.png),
            '--json',
            label='robustness',
        )
        if study.wait_for_exit(timeout=240) != 0:
            raise RuntimeError('the study failed')
        self.summary = json.loads([line for line in study.output.splitlines() if line.startswith('{')][-1])
        agreement = self.summary['analytic']['agreement_outside_band']
        if agreement < 0.995:
            raise RuntimeError(f'only {100 * agreement:.2f} % of the samples agree with K·T_d < π/2')

    def after(self):
        s, a = self.summary, self.summary['analytic']
        return [
            f'robustness: {s["samples"]} samples on {s["workers"]} workers, {100 * s["stable_fraction"]:.1f} % '
            f'stable; {100 * a["agreement_outside_band"]:.2f} % of the {a["samples_outside_band"]} samples '
            f'outside ±2 % agree with {a["boundary"]}',
            f'plot: {self.png}',
        ]


SCENES = [
    PublisherScene,
    FlightScene,
    DriveScene,
    NavigationScene,
    X80svEmulatedScene,
    AltitudeMissionScene,
    ArdroneEmulatedScene,
    RobustnessScene,
]


class Heartbeat:
    """Prints ``  ... <scene>: <n> s`` every ``period`` s while a scene runs, so that a long scene
    shows it is alive (in a log as in a terminal)."""

    def __init__(self, name: str, period: float = 10.0):
        self.name, self.period = name, period
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)
        self._started = time.monotonic()

    def _beat(self) -> None:
        while not self._stop.wait(self.period):
            print(f'  ... {self.name}: {time.monotonic() - self._started:.0f} s', flush=True)

    def __enter__(self) -> 'Heartbeat':
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def run_scene(scene: Scene, env: dict, domain_id: int) -> bool:
    # A probe of the scene's own, so that its publishers do not show up in later scenes' bags.
    scene.probe = ros_harness.Probe(domain_id, name=f'demo_{scene.name}')
    launch = ros_harness.Launcher(env)
    recorder = launch.run('mcap_bag', 'record', '-a', '-o', str(scene.bag), label='recorder')
    ok = True
    try:
        with Heartbeat(scene.name):
            recorder.wait_for_output('ready|Recording', timeout=30)
            scene.run(launch)
            time.sleep(0.5)  # let the last messages reach the recorder
    except Exception as exc:  # report the scene's failure with everything its processes printed
        print(f'scene {scene.name} FAILED: {exc}\n{launch.report()}', file=sys.stderr)
        ok = False
    codes = launch.shutdown_all()
    scene.probe.close()
    if ok and any(code != 0 for code in codes.values()):
        print(f'scene {scene.name}: unclean exits {codes}\n{launch.report()}', file=sys.stderr)
        ok = False
    return ok


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--out', default=None, help='output folder (default bags/demo_<timestamp>)')
    parser.add_argument('--only', nargs='*', default=None, help='scene names to run')
    args = parser.parse_args(argv)
    names = [scene_cls.name for scene_cls in SCENES]
    unknown = [name for name in args.only or () if name not in names]
    if unknown:
        print(f'demo: unknown scene(s) {", ".join(unknown)}; valid scenes: {", ".join(names)}', file=sys.stderr)
        return 2
    stamp = datetime.datetime.now().strftime('%Y_%m_%d-%H_%M_%S')
    out_dir = Path(args.out) if args.out else ROOT / 'bags' / f'demo_{stamp}'
    out_dir.mkdir(parents=True, exist_ok=False)
    lease = ros_harness.DomainLease()
    ros_harness.apply_discovery_env(os.environ, lease.domain_id)
    env = dict(os.environ, RCUTILS_COLORIZED_OUTPUT='0')
    failures, recorded = [], []
    try:
        for scene_cls in SCENES:
            if args.only and scene_cls.name not in args.only:
                continue
            scene = scene_cls(out_dir)
            print(f'\n=== {scene.name}: {scene.description}', flush=True)
            started = time.monotonic()
            if not run_scene(scene, env, lease.domain_id):
                failures.append(scene.name)
                continue
            print(
                f'--- recorded {scene.bag.relative_to(ROOT) if scene.bag.is_relative_to(ROOT) else scene.bag} '
                f'in {time.monotonic() - started:.1f} s',
                flush=True,
            )
            subprocess.run([RUN, 'mcap_bag', 'info', str(scene.bag)], check=True, env=env)
            recorded.append(str(scene.bag))
            try:
                for line in scene.after():
                    print(line)
            except Exception as exc:  # a plot that cannot be drawn means the run was wrong
                print(f'scene {scene.name}: {exc}', file=sys.stderr)
                failures.append(scene.name)
        if recorded:  # the run report: one page per scene bag and an index (prints their paths)
            print('\n=== report', flush=True)
            report = subprocess.run([RUN, 'bag_report', 'report', *recorded, '-o', str(out_dir / 'report')], env=env)
            if report.returncode:
                failures.append('report')
    finally:
        lease.release()
    if failures:
        print(f'\ndemo: {len(failures)} scene(s) failed: {", ".join(failures)}', file=sys.stderr)
        return 1
    print(f'\ndemo: all scenes recorded under {out_dir}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
