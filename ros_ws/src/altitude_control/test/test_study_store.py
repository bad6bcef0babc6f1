"""open_store (the robustness CLI's and nav_fsm's delay study's): memory without --out, a file with it."""

import pytest
from altitude_control.robustness import engine, results
from altitude_control.robustness.maps import FIRST_ORDER_STEP, studies
from altitude_control.robustness.study import StudySpec, parse_axis
from altitude_control.robustness.study_store import open_store


def _spec():
    return StudySpec(controller='p', plant='first_order', axes=[parse_axis('kp=0.5:8')], samples=10, task_size=4)


def test_without_out_the_records_stay_in_memory():
    assert isinstance(open_store(_spec(), None), engine.MemoryStore)
    assert isinstance(open_store(_spec(), ''), engine.MemoryStore)


def test_with_out_a_result_store_with_every_tasks_size(tmp_path):
    spec = _spec()
    store = open_store(spec, str(tmp_path / 'p.parquet'))
    assert isinstance(store, results.ResultStore)
    assert store.task_sizes == {0: 4, 1: 4, 2: 2}  # 10 samples in tasks of 4
    with pytest.raises(ValueError, match='pass --resume'):
        open_store(spec, str(tmp_path / 'p.parquet'))  # the partial state exists
    assert isinstance(open_store(spec, str(tmp_path / 'p.parquet'), resume=True), results.ResultStore)


def test_the_p_first_order_maps_keep_their_steps_and_seeds():
    maps = studies(grid=5, samples=30)
    for seed, sampling in enumerate(('continuous', 'sampled'), start=1):
        spec = maps[f'p_first_order_{sampling}']
        assert (spec.sampling, spec.step, spec.seed, spec.saturation, spec.samples) == (
            sampling,
            FIRST_ORDER_STEP[sampling],
            seed,
            0.0,
            30,
        )
    assert FIRST_ORDER_STEP == {'continuous': 0.002, 'sampled': 0.001}
    assert [a.name for a in maps['p_reduced_ball'].axes] == ['plant_gain', 'time_constant']
    assert maps['p_reduced_radius'].nominal == maps['p_reduced_ball'].nominal == {'delay': 0.37}
