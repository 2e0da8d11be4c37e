"""The result objects: read-only arrays, ``batch[i]`` and ``batch[i:j]``,
equality by value (equal to their pickles and copies), ``to_dict``, a batch's
per-run errors."""

import copy
import dataclasses
import pickle
import sys

import numpy as np
import pytest

import safb


@pytest.fixture(scope="module")
def batch():
    s = safb.Scenario.paper(2).replace(duration=0.05)
    x0 = np.zeros((4, 12))
    x0[:, 0] = [0.1, 0.2, -0.1, 0.05]
    return safb.simulate_batch(s, initial_states=x0, threads=1)


ARRAYS = ("t", "k", "x", "u", "estimates", "omega_r", "saturated")


def test_result_arrays_are_read_only(batch):
    r = safb.simulate(safb.Scenario.paper(2).replace(duration=0.01))
    for result in (r, batch, batch[0], batch[1:3]):
        for name in ARRAYS:
            a = getattr(result, name)
            assert not a.flags.writeable, f"{type(result).__name__}.{name} is writeable"
        with pytest.raises(ValueError, match="read-only"):
            result.x[0, 0] = 1.0
        # Nor can the flag be turned back on: the run's own arrays are frozen.
        with pytest.raises(ValueError):
            result.x.flags.writeable = True
    # The constructor holds read-only views: the caller's arrays stay writeable.
    fields = r.to_dict()
    mine = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in fields.items()}
    again = safb.SimulationResult(**mine)
    assert mine["x"].flags.writeable and not again.x.flags.writeable
    assert again == r


def test_batch_indexing_and_slicing(batch):
    assert len(batch) == 4
    one = batch[2]
    assert isinstance(one, safb.SimulationResult)
    np.testing.assert_array_equal(one.x, batch.x[2])
    np.testing.assert_equal(one.metrics, batch.metrics[2])  # NaN equal to NaN
    assert batch[-1] == batch[3] and batch[-4] == batch[0]
    part = batch[1:3]
    assert isinstance(part, safb.BatchResult) and len(part) == 2
    np.testing.assert_array_equal(part.x, batch.x[1:3])
    np.testing.assert_array_equal(part.t, batch.t)
    np.testing.assert_equal(part.metrics, batch.metrics[1:3])
    assert part[0] == batch[1]
    assert len(batch[::2]) == 2 and batch[::2][1] == batch[2]
    assert len(batch[::-1]) == 4 and batch[::-1][0] == batch[3]
    assert len(batch[10:]) == 0
    assert batch[:] == batch
    for bad in (4, -5, 10**30):
        with pytest.raises(IndexError):
            batch[bad]
    with pytest.raises(TypeError):
        batch["x"]
    with pytest.raises(TypeError):
        batch[1.0]


def test_results_compare_by_value(batch):
    r = safb.simulate(safb.Scenario.paper(2).replace(duration=0.01))
    assert r == pickle.loads(pickle.dumps(r))
    assert r == safb.simulate(safb.Scenario.paper(2).replace(duration=0.01))
    assert r != safb.simulate(safb.Scenario.paper(3).replace(duration=0.01))
    assert r != "not a result" and r != batch
    assert batch == pickle.loads(pickle.dumps(batch))
    assert batch != batch[:2]
    assert batch[0] != batch[1]
    assert safb.SimulationResult(**{**r.to_dict(), "metrics": None}) != r


def test_batch_errors_one_per_run(batch):
    assert batch.errors == (None,) * 4
    assert batch[1:3].errors == (None, None)
    failed = safb.BatchResult(**{**batch.to_dict(), "errors": (None, "run 1: tumbled", None, None)})
    assert failed != batch and failed[1:].errors == ("run 1: tumbled", None, None)
    assert failed[::-2].errors == (None, "run 1: tumbled")
    assert pickle.loads(pickle.dumps(failed)) == failed and "failed runs=1" in repr(failed)
    assert safb.BatchResult(**{**batch.to_dict(), "errors": ()}) == batch  # () is none failed
    with pytest.raises(ValueError, match="one per run"):
        safb.BatchResult(**{**batch.to_dict(), "errors": (None,) * 3})
    with pytest.raises(TypeError, match="errors"):
        safb.BatchResult(**{**batch.to_dict(), "errors": (None, 1, None, None)})


def test_results_copy_and_do_not_hash(batch):
    r = batch[0]
    for result in (r, batch):
        shallow, deep = copy.copy(result), copy.deepcopy(result)
        assert shallow == result and deep == result and type(deep) is type(result)
        assert not deep.x.flags.writeable and not np.shares_memory(deep.x, result.x)
        with pytest.raises(TypeError, match="unhashable"):
            hash(result)
        with pytest.raises(dataclasses.FrozenInstanceError):
            result.x = result.x  # type: ignore[misc]
    # A run's scores are its own: changing what batch[i] returns leaves the batch as it was.
    r.metrics["ticks"] = -1
    assert batch.metrics[0]["ticks"] == batch[0].metrics["ticks"] != -1
    assert batch[0] == batch[0] and batch[0] != r


@pytest.mark.skipif(sys.version_info < (3, 10), reason="keyword-only dataclass fields need Python 3.10")
def test_result_constructors_take_keywords_only(batch):
    fields = batch[0].to_dict()
    with pytest.raises(TypeError, match="positional"):
        safb.SimulationResult(*fields.values())
    with pytest.raises(TypeError, match="positional"):
        safb.BatchResult(*batch.to_dict().values())
