"""Navdata option layouts: tag → name and packed little-endian fields (docs/protocols/ardrone2.md
§3.4–3.6, from the SDK's ``navdata_common.h``; sizes checked against a real full-mode packet).

Each field is ``(name, code, count)`` with a :mod:`struct` code; ``count > 1`` is an array (a tuple
in decoded form). ``size`` includes the 4-byte TLV header, as on the wire.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

CHECKSUM_TAG = 0xFFFF


@dataclass(frozen=True)
class OptionLayout:
    tag: int
    name: str
    fields: tuple
    struct: struct.Struct = field(init=False, repr=False, compare=False)
    _names: tuple | None = field(init=False, repr=False, compare=False, default=None)
    _plan: tuple = field(init=False, repr=False, compare=False, default=())

    def __post_init__(self):
        fmt = '<' + ''.join(f'{count}{code}' if count > 1 else code for _, code, count in self.fields)
        object.__setattr__(self, 'struct', struct.Struct(fmt))
        names = tuple(name for name, _, _ in self.fields)
        scalar = all(count == 1 for _, _, count in self.fields)
        plan, i = [], 0
        for name, _code, count in self.fields:
            plan.append((name, i, i + count if count > 1 else None))
            i += count
        object.__setattr__(self, '_names', names if scalar else None)
        object.__setattr__(self, '_plan', tuple(plan))

    @property
    def size(self) -> int:
        """Wire size of the option including its 4-byte tag/size header."""
        return self.struct.size + 4


def _f(name, code, count=1):
    return (name, code, count)


_LAYOUTS = [
    OptionLayout(
        0,
        'demo',
        (
            _f('ctrl_state', 'I'),
            _f('vbat_flying_percentage', 'I'),
            _f('theta', 'f'),
            _f('phi', 'f'),
            _f('psi', 'f'),
            _f('altitude', 'i'),
            _f('vx', 'f'),
            _f('vy', 'f'),
            _f('vz', 'f'),
            _f('num_frames', 'I'),
            _f('detection_camera_rot', 'f', 9),
            _f('detection_camera_trans', 'f', 3),
            _f('detection_tag_index', 'I'),
            _f('detection_camera_type', 'I'),
            _f('drone_camera_rot', 'f', 9),
            _f('drone_camera_trans', 'f', 3),
        ),
    ),
    OptionLayout(1, 'time', (_f('time', 'I'),)),
    OptionLayout(
        2,
        'raw_measures',
        (
            _f('raw_accs', 'H', 3),
            _f('raw_gyros', 'h', 3),
            _f('raw_gyros_110', 'h', 2),
            _f('vbat_raw', 'I'),
            _f('us_debut_echo', 'H'),
            _f('us_fin_echo', 'H'),
            _f('us_association_echo', 'H'),
            _f('us_distance_echo', 'H'),
            _f('us_courbe_temps', 'H'),
            _f('us_courbe_valeur', 'H'),
            _f('us_courbe_ref', 'H'),
            _f('flag_echo_ini', 'H'),
            _f('nb_echo', 'H'),
            _f('sum_echo', 'I'),
            _f('alt_temp_raw', 'i'),
            _f('gradient', 'h'),
        ),
    ),
    OptionLayout(
        3,
        'phys_measures',
        (
            _f('accs_temp', 'f'),
            _f('gyro_temp', 'H'),
            _f('phys_accs', 'f', 3),
            _f('phys_gyros', 'f', 3),
            _f('alim3v3', 'I'),
            _f('vref_epson', 'I'),
            _f('vref_idg', 'I'),
        ),
    ),
    OptionLayout(4, 'gyros_offsets', (_f('offset_g', 'f', 3),)),
    OptionLayout(5, 'euler_angles', (_f('theta_a', 'f'), _f('phi_a', 'f'))),
    OptionLayout(
        6,
        'references',
        (
            _f('ref_theta', 'i'),
            _f('ref_phi', 'i'),
            _f('ref_theta_i', 'i'),
            _f('ref_phi_i', 'i'),
            _f('ref_pitch', 'i'),
            _f('ref_roll', 'i'),
            _f('ref_yaw', 'i'),
            _f('ref_psi', 'i'),
            _f('vx_ref', 'f'),
            _f('vy_ref', 'f'),
            _f('theta_mod', 'f'),
            _f('phi_mod', 'f'),
            _f('k_v_x', 'f'),
            _f('k_v_y', 'f'),
            _f('k_mode', 'I'),
            _f('ui_time', 'f'),
            _f('ui_theta', 'f'),
            _f('ui_phi', 'f'),
            _f('ui_psi', 'f'),
            _f('ui_psi_accuracy', 'f'),
            _f('ui_seq', 'i'),
        ),
    ),
    OptionLayout(
        7,
        'trims',
        (_f('angular_rates_trim_r', 'f'), _f('euler_angles_trim_theta', 'f'), _f('euler_angles_trim_phi', 'f')),
    ),
    OptionLayout(
        8,
        'rc_references',
        (
            _f('rc_ref_pitch', 'i'),
            _f('rc_ref_roll', 'i'),
            _f('rc_ref_yaw', 'i'),
            _f('rc_ref_gaz', 'i'),
            _f('rc_ref_ag', 'i'),
        ),
    ),
    OptionLayout(
        9,
        'pwm',
        (
            _f('motor', 'B', 4),
            _f('sat_motor', 'B', 4),
            _f('gaz_feed_forward', 'f'),
            _f('gaz_altitude', 'f'),
            _f('altitude_integral', 'f'),
            _f('vz_ref', 'f'),
            _f('u_pitch', 'i'),
            _f('u_roll', 'i'),
            _f('u_yaw', 'i'),
            _f('yaw_u_i', 'f'),
            _f('u_pitch_planif', 'i'),
            _f('u_roll_planif', 'i'),
            _f('u_yaw_planif', 'i'),
            _f('u_gaz_planif', 'f'),
            _f('current_motor', 'H', 4),
            _f('altitude_prop', 'f'),
            _f('altitude_der', 'f'),
        ),
    ),
    OptionLayout(
        10,
        'altitude',
        (
            _f('altitude_vision', 'i'),
            _f('altitude_vz', 'f'),
            _f('altitude_ref', 'i'),
            _f('altitude_raw', 'i'),
            _f('obs_acc_z', 'f'),
            _f('obs_alt', 'f'),
            _f('obs_x', 'f', 3),
            _f('obs_state', 'I'),
            _f('est_vb', 'f', 2),
            _f('est_state', 'I'),
        ),
    ),
    OptionLayout(11, 'vision_raw', (_f('vision_tx_raw', 'f'), _f('vision_ty_raw', 'f'), _f('vision_tz_raw', 'f'))),
    OptionLayout(12, 'vision_of', (_f('of_dx', 'f', 5), _f('of_dy', 'f', 5))),
    OptionLayout(
        13,
        'vision',
        (
            _f('vision_state', 'I'),
            _f('vision_misc', 'i'),
            _f('vision_phi_trim', 'f'),
            _f('vision_phi_ref_prop', 'f'),
            _f('vision_theta_trim', 'f'),
            _f('vision_theta_ref_prop', 'f'),
            _f('new_raw_picture', 'i'),
            _f('theta_capture', 'f'),
            _f('phi_capture', 'f'),
            _f('psi_capture', 'f'),
            _f('altitude_capture', 'i'),
            _f('time_capture', 'I'),
            _f('body_v', 'f', 3),
            _f('delta_phi', 'f'),
            _f('delta_theta', 'f'),
            _f('delta_psi', 'f'),
            _f('gold_defined', 'I'),
            _f('gold_reset', 'I'),
            _f('gold_x', 'f'),
            _f('gold_y', 'f'),
        ),
    ),
    OptionLayout(
        14,
        'vision_perf',
        (
            _f('time_szo', 'f'),
            _f('time_corners', 'f'),
            _f('time_compute', 'f'),
            _f('time_tracking', 'f'),
            _f('time_trans', 'f'),
            _f('time_update', 'f'),
            _f('time_custom', 'f', 20),
        ),
    ),
    OptionLayout(15, 'trackers_send', (_f('locked', 'i', 30), _f('point', 'i', 60))),
    OptionLayout(
        16,
        'vision_detect',
        (
            _f('nb_detected', 'I'),
            _f('type', 'I', 4),
            _f('xc', 'I', 4),
            _f('yc', 'I', 4),
            _f('width', 'I', 4),
            _f('height', 'I', 4),
            _f('dist', 'I', 4),
            _f('orientation_angle', 'f', 4),
            _f('rotation', 'f', 36),
            _f('translation', 'f', 12),
            _f('camera_source', 'I', 4),
        ),
    ),
    OptionLayout(17, 'watchdog', (_f('watchdog', 'i'),)),
    OptionLayout(18, 'adc_data_frame', (_f('version', 'I'), _f('data_frame', 'B', 32))),
    OptionLayout(
        19,
        'video_stream',
        (
            _f('quant', 'B'),
            _f('frame_size', 'I'),
            _f('frame_number', 'I'),
            _f('atcmd_ref_seq', 'I'),
            _f('atcmd_mean_ref_gap', 'I'),
            _f('atcmd_var_ref_gap', 'f'),
            _f('atcmd_ref_quality', 'I'),
            _f('out_bitrate', 'I'),
            _f('desired_bitrate', 'I'),
            _f('data', 'i', 5),
            _f('tcp_queue_level', 'I'),
            _f('fifo_queue_level', 'I'),
        ),
    ),
    OptionLayout(20, 'games', (_f('double_tap_counter', 'I'), _f('finish_line_counter', 'I'))),
    OptionLayout(
        21, 'pressure_raw', (_f('up', 'i'), _f('ut', 'h'), _f('temperature_meas', 'i'), _f('pression_meas', 'i'))
    ),
    OptionLayout(
        22,
        'magneto',
        (
            _f('mx', 'h'),
            _f('my', 'h'),
            _f('mz', 'h'),
            _f('magneto_raw', 'f', 3),
            _f('magneto_rectified', 'f', 3),
            _f('magneto_offset', 'f', 3),
            _f('heading_unwrapped', 'f'),
            _f('heading_gyro_unwrapped', 'f'),
            _f('heading_fusion_unwrapped', 'f'),
            _f('magneto_calibration_ok', 'B'),
            _f('magneto_state', 'I'),
            _f('magneto_radius', 'f'),
            _f('error_mean', 'f'),
            _f('error_var', 'f'),
        ),
    ),
    OptionLayout(
        23,
        'wind_speed',
        (
            _f('wind_speed', 'f'),
            _f('wind_angle', 'f'),
            _f('wind_compensation_theta', 'f'),
            _f('wind_compensation_phi', 'f'),
            _f('state_x', 'f', 6),
            _f('magneto_debug', 'f', 3),
        ),
    ),
    OptionLayout(
        24,
        'kalman_pressure',
        (
            _f('offset_pressure', 'f'),
            _f('est_z', 'f'),
            _f('est_zdot', 'f'),
            _f('est_bias_pwm', 'f'),
            _f('est_biais_pression', 'f'),
            _f('offset_us', 'f'),
            _f('prediction_us', 'f'),
            _f('cov_alt', 'f'),
            _f('cov_pwm', 'f'),
            _f('cov_vitesse', 'f'),
            _f('bool_effet_sol', 'I'),
            _f('somme_inno', 'f'),
            _f('flag_rejet_us', 'I'),
            _f('u_multisinus', 'f'),
            _f('gaz_altitude', 'f'),
            _f('flag_multisinus', 'I'),
            _f('flag_multisinus_debut', 'I'),
        ),
    ),
    OptionLayout(
        25,
        'hdvideo_stream',
        (
            _f('hdvideo_state', 'I'),
            _f('storage_fifo_nb_packets', 'I'),
            _f('storage_fifo_size', 'I'),
            _f('usbkey_size', 'I'),
            _f('usbkey_freespace', 'I'),
            _f('frame_number', 'I'),
            _f('usbkey_remaining_time', 'I'),
        ),
    ),
    OptionLayout(26, 'wifi', (_f('link_quality', 'I'),)),
    # SDK struct (12 bytes); firmware 2.4 sends a 216-byte GPS block under the same tag, which the
    # decoder keeps as raw bytes because its layout is not part of the SDK headers.
    OptionLayout(27, 'zimmu_3000', (_f('vzimmu_lsb', 'i'), _f('vzfind', 'f'))),
    OptionLayout(CHECKSUM_TAG, 'cks', (_f('cks', 'I'),)),
]

LAYOUTS: dict[int, OptionLayout] = {layout.tag: layout for layout in _LAYOUTS}
TAGS_BY_NAME: dict[str, int] = {layout.name: layout.tag for layout in _LAYOUTS}

# Tags that the real drone sends in full mode (navdata_options mask with every bit 0..27 set).
FULL_MODE_TAGS = tuple(range(0, 28))


def default_fields(tag: int) -> dict:
    """All fields of a known option set to zero (arrays as tuples of zeros)."""
    layout = LAYOUTS[tag]
    out = {}
    for name, code, count in layout.fields:
        zero = 0.0 if code == 'f' else 0
        out[name] = tuple([zero] * count) if count > 1 else zero
    return out


def unpack_fields(layout: OptionLayout, payload: bytes | memoryview, offset: int = 0) -> dict:
    """Decode ``layout.struct.size`` bytes of ``payload`` from ``offset`` into a field dict."""
    values = layout.struct.unpack_from(payload, offset)
    if layout._names is not None:
        return dict(zip(layout._names, values))
    return {name: values[start] if stop is None else values[start:stop] for name, start, stop in layout._plan}


def pack_fields(layout: OptionLayout, fields: Mapping) -> bytes:
    """Encode a field dict (missing fields = 0) into the option payload (without TLV header)."""
    flat: list = []
    for name, _code, count in layout.fields:
        value: Any = fields.get(name)
        if value is None:
            value = (0,) * count if count > 1 else 0
        if count > 1:
            value = tuple(value)
            if len(value) != count:
                raise ValueError(f'{layout.name}.{name}: expected {count} values, got {len(value)}')
            flat.extend(value)
        else:
            flat.append(value)
    return layout.struct.pack(*flat)
