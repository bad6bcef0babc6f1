"""Altitude controllers (P, PD, PV, LQR, MIT-rule MRAC, PD-MRAC, PV-MRAC with high-pass filter), design and
analysis tools, and the altitude-controller node."""
