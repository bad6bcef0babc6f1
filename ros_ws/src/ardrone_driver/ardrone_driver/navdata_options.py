"""Navdata option layouts: tag → name and packed little-endian fields (docs/protocols/ardrone2.md
§3.4–3.6, from the SDK's ``navdata_common.h``; sizes checked against a real full-mode packet).

Each field is ``(name, code, count)`` with a :mod:`struct` code; ``count > 1`` is an array (a tuple
in decoded form). ``size`` includes the 4-byte TLV header, as on the wire.
"""

from __future__ import annotations

import re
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


# One row per option, in the SDK's order: tag, name, then the fields in wire order as
# ``name:code`` or ``name:<count><code>`` (a :mod:`struct` code; a count makes an array). A line that
# starts with white space continues the option above. Tag 27: the SDK struct (12 bytes); firmware
# 2.4 sends a 216-byte GPS block under the same tag, which the decoder keeps as raw bytes because its
# layout is not part of the SDK headers.
_TABLE = """
0      demo            ctrl_state:I vbat_flying_percentage:I theta:f phi:f psi:f altitude:i vx:f vy:f vz:f
                       num_frames:I detection_camera_rot:9f detection_camera_trans:3f detection_tag_index:I
                       detection_camera_type:I drone_camera_rot:9f drone_camera_trans:3f
1      time            time:I
2      raw_measures    raw_accs:3H raw_gyros:3h raw_gyros_110:2h vbat_raw:I us_debut_echo:H us_fin_echo:H
                       us_association_echo:H us_distance_echo:H us_courbe_temps:H us_courbe_valeur:H
                       us_courbe_ref:H flag_echo_ini:H nb_echo:H sum_echo:I alt_temp_raw:i gradient:h
3      phys_measures   accs_temp:f gyro_temp:H phys_accs:3f phys_gyros:3f alim3v3:I vref_epson:I vref_idg:I
4      gyros_offsets   offset_g:3f
5      euler_angles    theta_a:f phi_a:f
6      references      ref_theta:i ref_phi:i ref_theta_i:i ref_phi_i:i ref_pitch:i ref_roll:i ref_yaw:i ref_psi:i
                       vx_ref:f vy_ref:f theta_mod:f phi_mod:f k_v_x:f k_v_y:f k_mode:I ui_time:f ui_theta:f
                       ui_phi:f ui_psi:f ui_psi_accuracy:f ui_seq:i
7      trims           angular_rates_trim_r:f euler_angles_trim_theta:f euler_angles_trim_phi:f
8      rc_references   rc_ref_pitch:i rc_ref_roll:i rc_ref_yaw:i rc_ref_gaz:i rc_ref_ag:i
9      pwm             motor:4B sat_motor:4B gaz_feed_forward:f gaz_altitude:f altitude_integral:f vz_ref:f
                       u_pitch:i u_roll:i u_yaw:i yaw_u_i:f u_pitch_planif:i u_roll_planif:i u_yaw_planif:i
                       u_gaz_planif:f current_motor:4H altitude_prop:f altitude_der:f
10     altitude        altitude_vision:i altitude_vz:f altitude_ref:i altitude_raw:i obs_acc_z:f obs_alt:f obs_x:3f
                       obs_state:I est_vb:2f est_state:I
11     vision_raw      vision_tx_raw:f vision_ty_raw:f vision_tz_raw:f
12     vision_of       of_dx:5f of_dy:5f
13     vision          vision_state:I vision_misc:i vision_phi_trim:f vision_phi_ref_prop:f vision_theta_trim:f
                       vision_theta_ref_prop:f new_raw_picture:i theta_capture:f phi_capture:f psi_capture:f
                       altitude_capture:i time_capture:I body_v:3f delta_phi:f delta_theta:f delta_psi:f
                       gold_defined:I gold_reset:I gold_x:f gold_y:f
14     vision_perf     time_szo:f time_corners:f time_compute:f time_tracking:f time_trans:f time_update:f
                       time_custom:20f
15     trackers_send   locked:30i point:60i
16     vision_detect   nb_detected:I type:4I xc:4I yc:4I width:4I height:4I dist:4I orientation_angle:4f
                       rotation:36f translation:12f camera_source:4I
17     watchdog        watchdog:i
18     adc_data_frame  version:I data_frame:32B
19     video_stream    quant:B frame_size:I frame_number:I atcmd_ref_seq:I atcmd_mean_ref_gap:I atcmd_var_ref_gap:f
                       atcmd_ref_quality:I out_bitrate:I desired_bitrate:I data:5i tcp_queue_level:I
                       fifo_queue_level:I
20     games           double_tap_counter:I finish_line_counter:I
21     pressure_raw    up:i ut:h temperature_meas:i pression_meas:i
22     magneto         mx:h my:h mz:h magneto_raw:3f magneto_rectified:3f magneto_offset:3f heading_unwrapped:f
                       heading_gyro_unwrapped:f heading_fusion_unwrapped:f magneto_calibration_ok:B magneto_state:I
                       magneto_radius:f error_mean:f error_var:f
23     wind_speed      wind_speed:f wind_angle:f wind_compensation_theta:f wind_compensation_phi:f state_x:6f
                       magneto_debug:3f
24     kalman_pressure offset_pressure:f est_z:f est_zdot:f est_bias_pwm:f est_biais_pression:f offset_us:f
                       prediction_us:f cov_alt:f cov_pwm:f cov_vitesse:f bool_effet_sol:I somme_inno:f
                       flag_rejet_us:I u_multisinus:f gaz_altitude:f flag_multisinus:I flag_multisinus_debut:I
25     hdvideo_stream  hdvideo_state:I storage_fifo_nb_packets:I storage_fifo_size:I usbkey_size:I
                       usbkey_freespace:I frame_number:I usbkey_remaining_time:I
26     wifi            link_quality:I
27     zimmu_3000      vzimmu_lsb:i vzfind:f
0xFFFF cks             cks:I
"""


def parse_layouts(table: str) -> list[OptionLayout]:
    """The :class:`OptionLayout` of each row of a layout table written as ``_TABLE`` is.

    Raises ValueError for a row without fields, a continuation line before the first row or a
    field that is not ``name:code`` / ``name:<count><code>``.
    """
    rows: list[list[str]] = []
    for line in table.splitlines():
        if not line.strip():
            continue
        if line[0].isspace():
            if not rows:
                raise ValueError(f'layout table: continuation line before the first option: {line.strip()!r}')
            rows[-1] += line.split()
        else:
            rows.append(line.split())
    layouts = []
    for tag, name, *specs in rows:
        if not specs:
            raise ValueError(f'layout table: option {name} has no fields')
        fields = []
        for spec in specs:
            match = re.fullmatch(r'(\w+):([1-9]\d*)?([bBhHiIqQf?])', spec)
            if match is None:
                raise ValueError(f'layout table: option {name}: field {spec!r} is not name:code or name:<count><code>')
            field_name, count, code = match.groups()
            fields.append((field_name, code, int(count) if count else 1))
        layouts.append(OptionLayout(int(tag, 0), name, tuple(fields)))
    return layouts


_LAYOUTS = parse_layouts(_TABLE)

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
