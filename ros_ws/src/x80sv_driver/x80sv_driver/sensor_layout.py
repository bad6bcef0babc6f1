"""Where the X80SV's range sensors sit in the robot packets (spec §5.2, §5.3, §6.1, §6.2).

IR #1 is the standard packet's IR field; IR #2…#7 are custom A/D channels 2…7. Sonars are the
standard packet's sonar bytes 0…. The n-th infrared / ultrasound sensor of the robot config
(``ir_N_link`` / ``sonar_N_link`` in config order) is the n-th entry of these lists.
"""

from __future__ import annotations

IR_CUSTOM_CHANNELS = (2, 3, 4, 5, 6, 7)  # IR #2…#7
MAX_IR = 1 + len(IR_CUSTOM_CHANNELS)
MAX_SONAR = 6


def ir_ad_values(standard, custom) -> list:
    """Raw A/D of IR #1…#7 from the latest standard and custom packets (``None`` if not yet seen)."""
    first = standard.ir_range if standard is not None else None
    rest = [custom.ad[ch] if custom is not None else None for ch in IR_CUSTOM_CHANNELS]
    return [first] + rest


def sonar_cm_values(standard) -> list:
    return list(standard.sonar) if standard is not None else [None] * MAX_SONAR


def split_ir_ad(values) -> tuple:
    """Inverse of :func:`ir_ad_values`: (standard IR A/D, {custom channel: A/D})."""
    values = list(values)
    if len(values) > MAX_IR:
        raise ValueError(f'{len(values)} IR sensors, the PMS5005 carries at most {MAX_IR}')
    first = values[0] if values else 0
    return first, dict(zip(IR_CUSTOM_CHANNELS, values[1:]))
