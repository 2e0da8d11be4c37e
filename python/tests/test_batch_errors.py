"""simulate_batch(errors="return"): a run that fails is that run's error, not the
batch's; the others are the runs they are alone."""

import pickle

import numpy as np
import pytest

import safb

# Rolling at 30 rad/s, the paper law's vehicle tips over within a tenth of a second.
OK = safb.Scenario(controller="paper", duration=0.5, initial_state=safb.State(attitude=[0.1, 0.0, 0.0]))
BAD = OK.replace(initial_state=safb.State(rates=[30.0, 0.0, 0.0]))


def test_a_failed_run_is_its_own_error():
    batch = safb.simulate_batch([OK, BAD, OK.replace(initial_state=safb.State(attitude=[0.2, 0, 0]))], errors="return")
    assert batch.errors[0] is None and batch.errors[2] is None
    alone = safb.simulate(BAD, on_error="truncate")
    stop = alone.stopped
    assert batch.errors[1] == f"the run stopped at tick {stop['tick']} (t = {stop['t']} s): {stop['error']}"
    assert isinstance(batch.errors, tuple) and len(batch.errors) == 3
    assert batch.metrics[1] is None and batch.metrics[0] is not None
    # The flown rows are the run's own, the rest NaN (saturated False).
    r = len(alone.t)
    np.testing.assert_array_equal(batch.x[1, :r], alone.x)
    np.testing.assert_array_equal(batch.u[1, :r], alone.u)
    assert 0 < r < len(batch.t) and np.isnan(batch.x[1, r:]).all() and np.isnan(batch.u[1, r:]).all()
    assert np.isnan(batch.omega_r[1, r:]).all() and np.isnan(batch.estimates[1, r:]).all()
    assert not batch.saturated[1, r:].any()
    # The other runs are what they are in a batch without the failure.
    good = safb.simulate_batch([OK, OK.replace(initial_state=safb.State(attitude=[0.2, 0, 0]))])
    np.testing.assert_array_equal(batch.x[[0, 2]], good.x)
    assert batch[0::2] == good
    assert good.errors == (None, None)


def test_run_0_failing_keeps_the_shared_time():
    batch = safb.simulate_batch([BAD, OK], errors="return")
    np.testing.assert_array_equal(batch.t, safb.simulate(OK).t)
    assert batch.errors[0] is not None and batch.errors[1] is None
    np.testing.assert_array_equal(batch.x[1], safb.simulate(OK).x)


def test_metrics_only_and_raise():
    batch = safb.simulate_batch([OK, BAD], record=False, errors="return")
    assert batch.errors[0] is None and "stopped" in batch.errors[1] and not batch.errors[1].startswith("run")
    assert batch.metrics[1] is None and batch.x.shape == (2, 0, 12)
    with pytest.raises(safb.SafbError, match="^run 1: the run stopped"):
        safb.simulate_batch([OK, BAD], record=False)
    with pytest.raises(ValueError, match="errors"):
        safb.simulate_batch([OK], errors="ignore")


def test_errors_slice_compare_and_pickle():
    batch = safb.simulate_batch([OK, BAD, OK], errors="return")
    assert batch[1:].errors == batch.errors[1:] and batch[::2].errors == (None, None)
    assert batch[1].metrics == {} and batch[0] == safb.simulate(OK)
    back = pickle.loads(pickle.dumps(batch))
    assert back == batch and back.errors == batch.errors and back.metrics[1] is None
    same = safb.BatchResult(**{**batch.to_dict(), "errors": [None, None, None]})
    assert same != batch
    with pytest.raises(ValueError, match="errors must have 3"):
        safb.BatchResult(**{**batch.to_dict(), "errors": [None]})
