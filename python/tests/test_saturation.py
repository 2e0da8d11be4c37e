"""Which channels saturated, per tick, on a run's rows: the rotor clip's on the paper plant, the
mixer's axes on a rigid body (what the law adapted with)."""

import numpy as np

import safb


def spinning(**changes):
    """The Crazyflie spinning at 60 rad/s in yaw: its mixer cuts the yaw torque first."""
    base = {
        "controller": "tracking",
        "duration": 0.2,
        "plant": {"model": "rigid_body"},
        "airframe": {"preset": "crazyflie"},
        "initial_state": safb.State(position=[0.0, 0.0, 1.0], rates=[0.0, 0.0, 60.0]),
    }
    base.update(changes)
    return safb.Scenario(**base)


def test_a_rigid_body_run_records_the_mixers_axes():
    r = safb.simulate(spinning())
    assert r.saturation.dtype == np.bool_ and r.saturation.shape == (len(r.t), 4)
    assert (r.saturation.any(axis=1) == r.saturated).all()
    thrust, roll, pitch, yaw = r.saturation.T
    assert (yaw & ~thrust & ~roll & ~pitch).sum() > 10


def test_a_paper_run_records_the_rotors_the_clip_touched():
    """A fast roll on the paper plant: the law's roll torque clips rotors 2 and 4 (roll, with
    them thrust and yaw), never 1 and 3 (pitch)."""
    s = safb.Scenario(
        controller="tracking",
        duration=1.0,
        params=safb.Params().with_thrust_to_weight(2.0),
        initial_state=safb.State(position=[0.0, 0.0, 1.0], rates=[6.0, 0.0, 0.0]),
    )
    r = safb.simulate(s)
    thrust, roll, pitch, yaw = r.saturation.T
    assert roll.sum() > 10 and not pitch.any()
    assert (thrust == r.saturated).all() and (yaw == r.saturated).all() and (roll == r.saturated).all()


def test_batches_slices_and_copies_keep_it():
    batch = safb.simulate_batch([spinning(), spinning(duration=0.2, initial_state=safb.State(position=[0, 0, 1.0]))])
    assert batch.saturation.shape == (2, len(batch.t), 4)
    assert (batch[0].saturation == batch.saturation[0]).all() and not batch.saturation[1].any()
    r = batch[0]
    assert safb.SimulationResult(**r.to_dict()) == r
    assert safb.BatchResult(**batch.to_dict()) == batch
