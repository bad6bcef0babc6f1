"""ROS-free analysis tools of the altitude loop (§2.5.2–2.5.3, §3.2.4–3.2.7, §5.3, §5.5, §7.3–7.6).

Modules: ``lambert_delay`` (Lambert-W delay estimate), ``dde_roots`` (characteristic roots of
retarded/neutral DDEs), ``stability_radius`` (real stability radius of (2.28)), ``sysid``
(ARX and reduced-model identification), ``delay_fit`` (delay and gain from a step response),
``bags`` (rosbag2 MCAP input), ``report`` (verdicts against the dissertation), ``jsonio`` and
``plots`` (output helpers).
"""
