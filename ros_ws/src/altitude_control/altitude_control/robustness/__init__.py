"""Robustness at scale: Monte-Carlo and grid studies of delay and model uncertainty on Dask.

* :mod:`.study` — the study (controller, plant, varied axes) and sample k's parameters;
* :mod:`.evaluate` — one task: a chunk of samples on :mod:`quad_sim.batch`, judged per sample;
* :mod:`.engine` — tasks on a Dask cluster (local by default), incremental result files, resume;
* :mod:`.results` — the result files (Parquet or CSV) and their partial state;
* :mod:`.boundaries` — the analytic boundaries (K·T_d < π/2, the discrete P loop, DDE roots, the
  real stability radius) the maps are compared with;
* :mod:`.plotting` — the stability / specification maps;
* :mod:`.cli` — ``altitude_analyze robustness``.
"""
