"""Results and models pickle (they cross process boundaries in multiprocessing, Dask and
Spark) and come back equal."""

from __future__ import annotations

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import pytest

import railrough

from conftest import IDENTIFY_OPTIONS


@pytest.fixture(scope="module")
def results(recording_path, model_path):
    model = railrough.Model.from_toml(model_path)
    return [
        railrough.derive_file(recording_path, model=model),
        railrough.identify_file(recording_path, model=model, **IDENTIFY_OPTIONS),
        railrough.separate_file(recording_path, model=model),
    ]


@pytest.mark.parametrize("protocol", [2, pickle.HIGHEST_PROTOCOL])
def test_results_pickle_round_trip(results, protocol):
    for result in results:
        back = pickle.loads(pickle.dumps(result, protocol=protocol))
        assert type(back) is type(result)
        assert back == result
        assert back.to_dict() == result.to_dict()
        assert back.to_json() == result.to_json()


def test_result_rebuilt_from_json_equals_result(results):
    for result in results:
        assert type(result).from_json(result.to_json(indent=2)) == result


def test_model_pickle_round_trip(model_path):
    model = railrough.Model.from_toml(model_path)
    back = pickle.loads(pickle.dumps(model))
    assert back == model
    assert back.to_dict() == model.to_dict()


def _derive_in_child(path, model):
    return railrough.derive_file(path, model=model)


def test_result_and_model_cross_a_process_boundary(recording_path, model_path, results):
    model = railrough.Model.from_toml(model_path)
    # spawn, not fork: the parent's native thread pool does not survive a fork.
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=spawn) as pool:
        from_child = pool.submit(_derive_in_child, str(recording_path), model).result()
    assert from_child == results[0]
