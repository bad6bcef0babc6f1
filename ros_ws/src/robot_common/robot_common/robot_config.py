"""Dr Robot X80SV geometry, read from the one parameter file ``robot_common/config/x80sv.yaml``.

The file is a ROS 2 parameter file (``/**: ros__parameters: {robot: {...}, sensors: {...}}``),
shared by the driver, the simulator and the navigator (docs/architecture.md §3). The same values reach a
node as dotted parameter names (``robot.wheel_radius``, ``sensors.ir_0_link.pose``, ...), so this
module converts between the file, the flat dotted dictionary and a typed :class:`RobotConfig`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import yaml

RADIATION_TYPES = ('infrared', 'ultrasound')

ROBOT_KEYS = {
    # name: type; every key is required in a parameter set.
    'wheel_radius': float,
    'wheel_separation': float,
    'encoder_counts_per_rev': int,
    'encoder_wrap': int,
    'footprint_radius': float,
    'max_wheel_speed': float,
    'max_wheel_acceleration': float,
    'max_linear_speed': float,
    'max_angular_speed': float,
    'left_motor_channel': int,
    'right_motor_channel': int,
    'left_motor_sign': int,
    'right_motor_sign': int,
}
SENSOR_KEYS = {
    'pose': list,
    'field_of_view': float,
    'min_range': float,
    'max_range': float,
    'noise_std': float,
    'radiation_type': str,
}
_POSITIVE = (
    'wheel_radius',
    'wheel_separation',
    'encoder_counts_per_rev',
    'encoder_wrap',
    'footprint_radius',
    'max_wheel_speed',
    'max_wheel_acceleration',
    'max_linear_speed',
    'max_angular_speed',
)


@dataclass(frozen=True)
class RangeSensorSpec:
    """One range sensor, mounted at (x, y, yaw) in ``base_link``; ranges in metres."""

    frame_id: str
    x: float
    y: float
    yaw: float
    field_of_view: float
    min_range: float
    max_range: float
    noise_std: float
    radiation_type: str  # 'infrared' | 'ultrasound'

    def __post_init__(self):
        for name in ('x', 'y', 'yaw', 'field_of_view', 'min_range', 'max_range', 'noise_std'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'sensor {self.frame_id}: {name} must be finite')
        if self.radiation_type not in RADIATION_TYPES:
            raise ValueError(
                f'sensor {self.frame_id}: radiation_type must be one of {RADIATION_TYPES}, got {self.radiation_type!r}'
            )
        if not 0.0 <= self.field_of_view < math.pi:
            raise ValueError(f'sensor {self.frame_id}: field_of_view must be in [0, pi), got {self.field_of_view}')
        if not 0.0 <= self.min_range <= self.max_range:
            raise ValueError(
                f'sensor {self.frame_id}: need 0 <= min_range <= max_range, got {self.min_range}, {self.max_range}'
            )
        if self.noise_std < 0.0:
            raise ValueError(f'sensor {self.frame_id}: noise_std must be >= 0')


@dataclass(frozen=True)
class RobotConfig:
    """Wheel geometry, limits and sensors of a differential-drive robot (SI units)."""

    wheel_radius: float  # R in (3.1), (3.3) [m]
    wheel_separation: float  # L in (3.1), (3.3) [m]
    encoder_counts_per_rev: int
    encoder_wrap: int  # the encoder position counter counts modulo this
    footprint_radius: float  # collision circle about base_link [m]
    max_wheel_speed: float  # at the tyre [m/s]
    max_wheel_acceleration: float  # at the tyre [m/s^2]
    max_linear_speed: float  # commanded linear.x limit [m/s]
    max_angular_speed: float  # commanded angular.z limit [rad/s]
    left_motor_channel: int
    right_motor_channel: int
    left_motor_sign: int
    right_motor_sign: int
    sensors: tuple[RangeSensorSpec, ...] = ()

    def __post_init__(self):
        for name in _POSITIVE:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'robot.{name} must be positive and finite, got {value}')
        for name in ('left_motor_sign', 'right_motor_sign'):
            if getattr(self, name) not in (-1, 1):
                raise ValueError(f'robot.{name} must be +1 or -1, got {getattr(self, name)}')
        frames = [s.frame_id for s in self.sensors]
        if len(set(frames)) != len(frames):
            raise ValueError(f'duplicate sensor frame ids: {frames}')

    @property
    def ir_sensors(self) -> tuple[RangeSensorSpec, ...]:
        """The infrared range sensors, in configuration order."""
        return tuple(s for s in self.sensors if s.radiation_type == 'infrared')

    @property
    def sonar_sensors(self) -> tuple[RangeSensorSpec, ...]:
        """The ultrasonic range sensors, in configuration order."""
        return tuple(s for s in self.sensors if s.radiation_type == 'ultrasound')

    @property
    def max_wheel_angular_speed(self) -> float:
        """Wheel speed limit in rad/s."""
        return self.max_wheel_speed / self.wheel_radius

    @property
    def max_wheel_angular_acceleration(self) -> float:
        """Wheel acceleration limit in rad/s^2."""
        return self.max_wheel_acceleration / self.wheel_radius

    def sensor(self, frame_id: str) -> RangeSensorSpec:
        """The sensor whose frame is ``frame_id`` (None when there is none)."""
        for spec in self.sensors:
            if spec.frame_id == frame_id:
                return spec
        raise KeyError(f'no range sensor with frame id {frame_id!r}')


def default_config_path() -> Path:
    """``x80sv.yaml`` from this package's installed share directory, else from the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory

        path = Path(get_package_share_directory('robot_common')) / 'config' / 'x80sv.yaml'
        if path.is_file():
            return path
    except Exception:  # not installed / no ament index: use the source tree
        pass
    return Path(__file__).resolve().parents[1] / 'config' / 'x80sv.yaml'


def load_robot_parameters(path: str | os.PathLike | None = None) -> dict:
    """The flat dotted-name parameter dictionary of a parameter file (default: x80sv.yaml).

    Raises FileNotFoundError for a missing file and ValueError for one that is not a ROS 2
    parameter file.
    """
    path = Path(path) if path is not None else default_config_path()
    if not path.is_file():
        raise FileNotFoundError(f'robot parameter file not found: {path}')
    with open(path) as handle:
        document = yaml.safe_load(handle)
    if not isinstance(document, dict):
        raise ValueError(f'{path}: expected a ROS 2 parameter file (mapping), got {type(document).__name__}')
    if 'robot' in document:  # a bare parameter mapping without the node root
        params = document
    else:
        roots = [v for v in document.values() if isinstance(v, dict) and 'ros__parameters' in v]
        if not roots:
            raise ValueError(f'{path}: no "<node>: ros__parameters:" section')
        params = {}
        for root in roots:
            params.update(root['ros__parameters'])
    return flatten_parameters(params)


def flatten_parameters(tree: dict, prefix: str = '') -> dict:
    """Nested parameter mapping → ``{'robot.wheel_radius': 0.085, ...}`` (ROS dotted names)."""
    flat = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten_parameters(value, name + '.'))
        else:
            flat[name] = value
    return flat


def load_robot_config(path: str | os.PathLike | None = None) -> RobotConfig:
    """Read the robot parameter file (default: this package's ``config/x80sv.yaml``).

    Raises as :func:`load_robot_parameters`.
    """
    return robot_config_from_parameters(load_robot_parameters(path))


def _get(flat: dict, name: str, kind):
    if name not in flat:
        raise ValueError(f'missing robot parameter {name!r}')
    value = flat[name]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f'parameter {name!r} must be a number, got {value!r}')
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
            raise ValueError(f'parameter {name!r} must be an integer, got {value!r}')
        return int(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f'parameter {name!r} must be a string, got {value!r}')
        return value
    if kind is list:
        if isinstance(value, (str, bytes)) or not hasattr(value, '__len__'):
            raise ValueError(f'parameter {name!r} must be a list, got {value!r}')
        return list(value)
    raise TypeError(kind)


def robot_config_from_parameters(flat: dict) -> RobotConfig:
    """Dotted ROS parameter names (``robot.*``, ``sensors.ir_frames``, ``sensors.<frame>.*``) → config."""
    robot = {key: _get(flat, f'robot.{key}', kind) for key, kind in ROBOT_KEYS.items()}
    frames = []
    for group in ('ir_frames', 'sonar_frames'):
        name = f'sensors.{group}'
        frames += [str(f) for f in _get(flat, name, list)] if name in flat else []
    sensors = []
    for frame in frames:
        pose = _get(flat, f'sensors.{frame}.pose', list)
        if len(pose) != 3:
            raise ValueError(f'parameter sensors.{frame}.pose must be [x, y, yaw], got {pose!r}')
        sensors.append(
            RangeSensorSpec(
                frame_id=frame,
                x=float(pose[0]),
                y=float(pose[1]),
                yaw=float(pose[2]),
                **{
                    key: _get(flat, f'sensors.{frame}.{key}', kind)
                    for key, kind in SENSOR_KEYS.items()
                    if key != 'pose'
                },
            )
        )
    return RobotConfig(sensors=tuple(sensors), **robot)


def robot_parameters(config: RobotConfig) -> dict:
    """The inverse of :func:`robot_config_from_parameters`: ``RobotConfig`` → dotted names.

    Nodes declare these (read-only) with the file's values as defaults.
    """
    flat = {f'robot.{key}': getattr(config, key) for key in ROBOT_KEYS}
    flat['sensors.ir_frames'] = [s.frame_id for s in config.ir_sensors]
    flat['sensors.sonar_frames'] = [s.frame_id for s in config.sonar_sensors]
    for spec in config.sensors:
        prefix = f'sensors.{spec.frame_id}.'
        flat[prefix + 'pose'] = [spec.x, spec.y, spec.yaw]
        for key in SENSOR_KEYS:
            if key != 'pose':
                flat[prefix + key] = getattr(spec, key)
    return flat
