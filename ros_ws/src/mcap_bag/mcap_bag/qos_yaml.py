"""``offered_qos_profiles`` as rosbag2 writes and reads it (docs/architecture.md §4.4).

A profile is a plain dict with the rosbag2 keys: ``history``, ``depth``, ``reliability``,
``durability``, ``deadline``/``lifespan``/``liveliness_lease_duration`` (``{sec, nsec}``),
``liveliness`` and ``avoid_ros_namespace_conventions``. Version 9 (Jazzy) writes the policies as
strings; version <= 8 wrote integers. :func:`parse_profiles` accepts both, as a YAML string or an
already-parsed list, and normalises to the string form.
"""

from __future__ import annotations

from typing import Any

import yaml

from .errors import BagError

INFINITE_SEC = 9223372036
INFINITE_NSEC = 854775807
INFINITE_NS = INFINITE_SEC * 1_000_000_000 + INFINITE_NSEC

# rmw enum order (rmw/types.h), used by metadata versions <= 8.
HISTORY = ('system_default', 'keep_last', 'keep_all', 'unknown')
RELIABILITY = ('system_default', 'reliable', 'best_effort', 'unknown', 'best_available')
DURABILITY = ('system_default', 'transient_local', 'volatile', 'unknown', 'best_available')
LIVELINESS = ('system_default', 'automatic', 'manual_by_node', 'manual_by_topic', 'unknown', 'best_available')
_POLICIES = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY, 'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')


def duration_from_ns(nanoseconds: int) -> dict:
    """``{sec, nsec}`` of a duration in ns; the rmw 'infinite' value maps to rosbag2's sentinel."""
    nanoseconds = min(int(nanoseconds), INFINITE_NS)
    return {'sec': nanoseconds // 1_000_000_000, 'nsec': nanoseconds % 1_000_000_000}


def duration_to_ns(value: dict) -> int:
    return int(value.get('sec', 0)) * 1_000_000_000 + int(value.get('nsec', 0))


def make_profile(
    history='unknown',
    depth=0,
    reliability='reliable',
    durability='volatile',
    deadline_ns=0,
    lifespan_ns=0,
    liveliness='automatic',
    lease_ns=0,
    avoid_ros_namespace_conventions=False,
) -> dict:
    """A profile dict in the rosbag2 v9 form."""
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': duration_from_ns(deadline_ns),
        'lifespan': duration_from_ns(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': duration_from_ns(lease_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def _policy_name(key: str, value) -> str:
    names = _POLICIES[key]
    if isinstance(value, bool):
        raise BagError(f'offered_qos_profiles: {key} has a boolean value')
    if isinstance(value, int):
        if not 0 <= value < len(names):
            raise BagError(f'offered_qos_profiles: {key} value {value} is out of range')
        return names[value]
    text = str(value).strip().lower()
    if text not in names:
        raise BagError(f'offered_qos_profiles: unknown {key} {value!r}')
    return text


def normalise_profile(raw: dict) -> dict:
    """One profile in v9 form from either the v9 (strings) or the <= v8 (integers) encoding."""
    if not isinstance(raw, dict):
        raise BagError(f'offered_qos_profiles: a profile must be a map, got {type(raw).__name__}')
    profile = make_profile()
    for key in _POLICIES:
        if key in raw:
            profile[key] = _policy_name(key, raw[key])
    if 'depth' in raw:
        profile['depth'] = int(raw['depth'])
    for key in _DURATIONS:
        if isinstance(raw.get(key), dict):
            profile[key] = duration_from_ns(duration_to_ns(raw[key]))
    if 'avoid_ros_namespace_conventions' in raw:
        profile['avoid_ros_namespace_conventions'] = bool(raw['avoid_ros_namespace_conventions'])
    return profile


def parse_profiles(value) -> list[dict]:
    """Profiles from a metadata.yaml v9 list, a v<=8 YAML string, or an MCAP channel string."""
    if value is None or value == '':
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise BagError(f'offered_qos_profiles is not valid YAML: {exc}') from None
        if value is None:
            return []
    if not isinstance(value, list):
        raise BagError('offered_qos_profiles must be a list of profiles')
    return [normalise_profile(p) for p in value]


def dump_profiles(profiles: list[dict]) -> str:
    """The YAML string rosbag2 stores in MCAP channel metadata (v9 form)."""
    if not profiles:
        return ''
    return yaml.safe_dump([normalise_profile(p) for p in profiles], sort_keys=False, default_flow_style=False)


def adapt_to_offers(profiles: list[dict]) -> tuple[str, str]:
    """(reliability, durability) compatible with every offer, as ``ros2 bag`` chooses them.

    Reliable only if every publisher offers reliable; transient_local only if every publisher
    offers it. With no offers the result is ('unknown', 'unknown') and the caller decides.
    """
    if not profiles:
        return 'unknown', 'unknown'
    reliable = all(p['reliability'] == 'reliable' for p in profiles)
    transient = all(p['durability'] == 'transient_local' for p in profiles)
    return ('reliable' if reliable else 'best_effort', 'transient_local' if transient else 'volatile')


_OVERRIDE_POLICIES = {
    'history': ('system_default', 'keep_last', 'keep_all'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'best_available'),
    'liveliness': ('system_default', 'automatic', 'manual_by_topic', 'best_available'),
}
_OVERRIDE_VALUES = ('depth', 'avoid_ros_namespace_conventions')


def parse_qos_overrides(document, source: str = '--qos-profile-overrides-path') -> dict[str, dict]:
    """``{topic: {policy: value}}`` of a ``--qos-profile-overrides-path`` YAML document.

    The format is ros2 bag's: a map from topic name to a QoS profile whose keys are ``history``,
    ``depth``, ``reliability``, ``durability``, ``deadline``, ``lifespan``, ``liveliness``,
    ``liveliness_lease_duration`` (``{sec, nsec}``) and ``avoid_ros_namespace_conventions``.
    Returns the validated profiles (policy names lower-case, durations in ns); raises BagError
    naming the topic and key for anything else.
    """
    if not isinstance(document, dict):
        raise BagError(f'{source}: expected a map of topic names to QoS profiles')
    result = {}
    for topic, profile in document.items():
        if not isinstance(profile, dict):
            raise BagError(f'{source}: {topic}: expected a map of QoS policies')
        clean: dict[str, Any] = {}
        for key, value in profile.items():
            if key in _OVERRIDE_POLICIES:
                text = str(value).strip().lower()
                if text not in _OVERRIDE_POLICIES[key]:
                    raise BagError(
                        f'{source}: {topic}: unknown {key} {value!r} (one of {", ".join(_OVERRIDE_POLICIES[key])})'
                    )
                clean[key] = text
            elif key in _DURATIONS:
                if not isinstance(value, dict) or not {'sec', 'nsec'} <= set(value):
                    raise BagError(f'{source}: {topic}: {key} must include both seconds (sec) and nanoseconds (nsec)')
                try:
                    nanoseconds = duration_to_ns(value)
                except (TypeError, ValueError):
                    raise BagError(f'{source}: {topic}: {key} must be integers') from None
                if nanoseconds < 0:
                    raise BagError(f'{source}: {topic}: {key} may not be negative')
                clean[key] = nanoseconds
            elif key in _OVERRIDE_VALUES:
                if key == 'depth' and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                    raise BagError(f'{source}: {topic}: depth must be an integer >= 0')
                clean[key] = value if key == 'depth' else bool(value)
            else:
                raise BagError(f'{source}: {topic}: unexpected key {key!r} for a QoS profile')
        name = str(topic).strip()
        result[name if name.startswith('/') else '/' + name] = clean
    return result
