"""Trials a run leaves RUNNING: a Ctrl-C between Optuna's ask and the objective's first
line leaves a trial without ``host`` / ``pid``; the interrupted run fails it at once
when no other live run could own it (before, only the next run did)."""

from __future__ import annotations

import os
import socket
import time

import pytest

from reachpark.studies.tune_storage import fail_orphans, session_mark

optuna = pytest.importorskip("optuna")


def _study(tmp_path):
    url = f"sqlite:///{tmp_path / 'o.db'}"
    storage = optuna.storages.RDBStorage(url)
    st = optuna.create_study(study_name="s", storage=storage)
    session_mark(st, storage, open_=True)
    st.ask()  # interrupted before the objective claimed it
    return st, storage


def _states(st):
    return [t.state.name for t in st.get_trials(deepcopy=False)]


def test_interrupted_run_fails_its_unclaimed_trial(tmp_path):
    st, storage = _study(tmp_path)
    assert fail_orphans(st, storage, pid=os.getpid()) == 1
    assert _states(st) == ["FAIL"]


@pytest.mark.parametrize(
    "other",
    [
        lambda: f"session {socket.gethostname()} {os.getppid()}",  # a live run here
        lambda: "session elsewhere 12345",  # a run on another machine
    ],
)
def test_unclaimed_trial_is_left_while_another_run_may_own_it(tmp_path, other):
    st, storage = _study(tmp_path)
    st.set_user_attr(other(), time.time())
    assert fail_orphans(st, storage, pid=os.getpid()) == 0
    assert _states(st) == ["RUNNING"]


def test_claimed_trial_of_another_live_process_is_left(tmp_path):
    st, storage = _study(tmp_path)
    (t,) = st.get_trials(deepcopy=False)
    tid = storage.get_trial_id_from_study_id_trial_number(
        storage.get_study_id_from_name("s"), t.number
    )
    storage.set_trial_user_attr(tid, "host", socket.gethostname())
    storage.set_trial_user_attr(tid, "pid", os.getppid())
    assert fail_orphans(st, storage, pid=os.getpid()) == 0
    assert _states(st) == ["RUNNING"]


@pytest.mark.parametrize("attr", ["host", "pid"])
def test_trial_claimed_halfway_is_failed_when_nobody_can_own_it(tmp_path, attr):
    """A kill between the objective's two writes leaves ``host`` without ``pid`` (or
    the reverse): such a trial is treated as unclaimed, not left RUNNING for good."""
    st, storage = _study(tmp_path)
    (t,) = st.get_trials(deepcopy=False)
    tid = storage.get_trial_id_from_study_id_trial_number(
        storage.get_study_id_from_name("s"), t.number
    )
    value = socket.gethostname() if attr == "host" else os.getppid()
    storage.set_trial_user_attr(tid, attr, value)
    assert fail_orphans(st, storage, pid=os.getpid()) == 1
    assert _states(st) == ["FAIL"]


def test_trial_claimed_halfway_is_left_while_another_run_may_own_it(tmp_path):
    st, storage = _study(tmp_path)
    st.set_user_attr(f"session {socket.gethostname()} {os.getppid()}", time.time())
    (t,) = st.get_trials(deepcopy=False)
    tid = storage.get_trial_id_from_study_id_trial_number(
        storage.get_study_id_from_name("s"), t.number
    )
    storage.set_trial_user_attr(tid, "host", socket.gethostname())
    assert fail_orphans(st, storage, pid=os.getpid()) == 0
    assert _states(st) == ["RUNNING"]
