"""Deterministic, counter-derived message contents for the demo publisher and the tests.

ROS-free: a message is described as a nested dict of field values (lists for sequences and
arrays). :func:`content` gives the fields of message number ``k`` of a topic, :func:`mismatches`
compares any message object (rclpy or rosbags) against such a dict. Float32 fields use dyadic
fractions so they round-trip exactly.
"""

from __future__ import annotations

import math
from typing import Any, Callable

# (relative topic name, type): the set the acceptance criteria require.
TOPICS = (
    ('odom', 'nav_msgs/msg/Odometry'),
    ('range', 'sensor_msgs/msg/Range'),
    ('cmd_vel', 'geometry_msgs/msg/Twist'),
    ('imu', 'sensor_msgs/msg/Imu'),
    ('chatter', 'std_msgs/msg/String'),
    ('altitude', 'std_msgs/msg/Float64'),
    ('diagnostics', 'diagnostic_msgs/msg/DiagnosticArray'),
)


def _header(k: int, frame: str) -> dict:
    return {'stamp': {'sec': 1000 + k, 'nanosec': (k * 1_000_003) % 1_000_000_000}, 'frame_id': frame}


def _vector(k: int, scale: float) -> dict:
    return {'x': scale * k, 'y': -scale * k / 3.0, 'z': scale * math.sin(k)}


def content(type_name: str, k: int) -> dict:
    """Field values of message ``k`` (0, 1, 2, …) of ``type_name``."""
    if type_name == 'nav_msgs/msg/Odometry':
        half = 0.01 * k
        return {
            'header': _header(k, 'odom'),
            'child_frame_id': 'base_link',
            'pose': {
                'pose': {
                    'position': _vector(k, 0.1),
                    'orientation': {'x': 0.0, 'y': 0.0, 'z': math.sin(half), 'w': math.cos(half)},
                },
                'covariance': [0.001 * (i + k % 7) for i in range(36)],
            },
            'twist': {
                'twist': {'linear': _vector(k, 0.05), 'angular': _vector(k, 0.02)},
                'covariance': [0.002 * (i - k % 5) for i in range(36)],
            },
        }
    if type_name == 'sensor_msgs/msg/Range':
        return {
            'header': _header(k, 'sonar'),
            'radiation_type': k % 2,
            'field_of_view': 0.5,
            'min_range': 0.03125,
            'max_range': 4.0,
            'range': 0.25 + (k % 16) * 0.125,
            'variance': 2.0**-10 * (1 + k % 4),
        }
    if type_name == 'geometry_msgs/msg/Twist':
        return {'linear': _vector(k, 0.3), 'angular': _vector(k, -0.7)}
    if type_name == 'sensor_msgs/msg/Imu':
        return {
            'header': _header(k, 'imu_link'),
            'orientation': {'x': 0.0, 'y': 0.0, 'z': math.sin(0.02 * k), 'w': math.cos(0.02 * k)},
            'orientation_covariance': [1e-3 * (i + 1) for i in range(9)],
            'angular_velocity': _vector(k, 0.004),
            'angular_velocity_covariance': [1e-4 * (i + k % 3) for i in range(9)],
            'linear_acceleration': {'x': 0.01 * k, 'y': 0.0, 'z': 9.80665},
            'linear_acceleration_covariance': [1e-2 * (9 - i) for i in range(9)],
        }
    if type_name == 'std_msgs/msg/String':
        return {'data': f'hello {k}'}
    if type_name == 'std_msgs/msg/Float64':
        return {'data': 1.5 + k / 7.0}
    if type_name == 'diagnostic_msgs/msg/DiagnosticArray':
        return {
            'header': _header(k, ''),
            'status': [
                {
                    'level': k % 3,
                    'name': 'demo: motors',
                    'message': f'cycle {k}',
                    'hardware_id': 'demo',
                    'values': [
                        {'key': 'count', 'value': str(k)},
                        {'key': 'parity', 'value': 'even' if k % 2 == 0 else 'odd'},
                    ],
                },
                {'level': 0, 'name': 'demo: battery', 'message': 'ok', 'hardware_id': 'demo', 'values': []},
            ],
        }
    raise KeyError(f'no demo content for {type_name}')


def _scalar(value):
    if isinstance(value, (bytes, bytearray)) and len(value) == 1:  # rclpy 'byte' fields
        return value[0]
    if hasattr(value, 'item') and not isinstance(value, (str, bytes)):  # numpy scalars
        return value.item()
    return value


def mismatches(obj, expected: dict, path: str = '') -> list[str]:
    """Fields of ``obj`` that differ from ``expected`` (empty list: equal)."""
    found = []
    for name, want in expected.items():
        where = f'{path}.{name}' if path else name
        if not hasattr(obj, name):
            found.append(f'{where}: missing')
            continue
        have = getattr(obj, name)
        if isinstance(want, dict):
            found += mismatches(have, want, where)
        elif isinstance(want, list):
            have = list(have)
            if len(have) != len(want):
                found.append(f'{where}: length {len(have)} != {len(want)}')
            elif want and isinstance(want[0], dict):
                for i, (h, w) in enumerate(zip(have, want)):
                    found += mismatches(h, w, f'{where}[{i}]')
            elif [_scalar(v) for v in have] != want:
                found.append(f'{where}: {have} != {want}')
        elif _scalar(have) != want:
            found.append(f'{where}: {have!r} != {want!r}')
    return found


def counter_of(type_name: str, fields_or_obj) -> int:
    """Recover ``k`` from a message, so tests can match received to published messages."""
    get: Callable[[str], Any] = (
        fields_or_obj.get if isinstance(fields_or_obj, dict) else lambda name: getattr(fields_or_obj, name)
    )
    if type_name == 'std_msgs/msg/String':
        return int(get('data').split()[-1])
    if type_name == 'std_msgs/msg/Float64':
        return round((get('data') - 1.5) * 7.0)
    if type_name == 'geometry_msgs/msg/Twist':
        linear = get('linear')
        x = linear['x'] if isinstance(linear, dict) else linear.x
        return round(x / 0.3)
    header = get('header')
    stamp = header['stamp'] if isinstance(header, dict) else header.stamp
    sec = stamp['sec'] if isinstance(stamp, dict) else stamp.sec
    return int(sec) - 1000
