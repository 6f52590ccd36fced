"""The log format (npz, csv), its checks, and the signals made from a log."""

import io
import warnings
import zipfile

import numpy as np
import pytest

import pinadapt
from pinadapt.logs import LogWarning, RobotLog, read_log, write_log
from pinadapt.logs import format as log_format
from pinadapt.studies.log_signals import Filtering, clean, gap_threshold, smooth, split

JOINTS = ("j1", "j2")


def small_log(n=50, dq=True, seed=0):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.7e-3, 1.3e-3, n))
    q, tau = rng.standard_normal((2, n, 2))
    return RobotLog(t, q, tau, JOINTS, rng.standard_normal((n, 2)) if dq else None)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
@pytest.mark.parametrize("with_dq", [True, False])
def test_a_log_reads_back_equal_in_both_formats(tmp_path, suffix, with_dq):
    log = small_log(dq=with_dq)
    log.desired["q_des"] = log.q + 1.0
    back = read_log(write_log(log, tmp_path / f"log{suffix}"))
    assert back.joints == JOINTS
    for name in ("t", "q", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))
    assert (back.dq is None) == (not with_dq)
    if with_dq:
        np.testing.assert_array_equal(back.dq, log.dq)
    np.testing.assert_array_equal(back.desired["q_des"], log.q + 1.0)


def test_csv_columns_may_come_in_any_order_and_are_matched_by_name(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("tau:b,q:a,t,q:b,tau:a\n1,2,0.0,3,4\n5,6,0.001,7,8\n")
    log = read_log(path)
    assert log.joints == ("a", "b")
    np.testing.assert_array_equal(log.q, [[2, 3], [6, 7]])
    np.testing.assert_array_equal(log.tau, [[4, 1], [8, 5]])
    np.testing.assert_array_equal(log.t, [0.0, 0.001])


def test_an_npz_without_joint_names_warns_when_matched_and_takes_the_first_joints(tmp_path, ur5):
    from pinadapt.studies.log_matching import match

    n = 20
    t = np.arange(n) * 1e-3
    np.savez(tmp_path / "log.npz", t=t, q=np.zeros((n, 6)), tau=np.zeros((n, 6)))
    log = read_log(tmp_path / "log.npz")
    with pytest.warns(pinadapt.PinadaptWarning, match="does not name its joints"):
        matched = match(ur5, log)
    assert matched.log.joints == tuple(ur5.joint_names)


BAD_CSV = [
    ("t,q:a,tau:a\n0,1,2\n0.002,1,2\n0.001,1,2\n", "time goes backwards at sample 2"),
    ("t,q:a,tau:a\n0,1,2\n0.001,nan,2\n", r"q:a at sample 1 .* is nan"),
    ("t,q:a,tau:a\n0,1,2\n0.001,inf,2\n", r"q:a at sample 1"),
    ("t,q:a,tau:a\n0,1,2\nnan,1,2\n", "t at sample 1 is nan"),
    ("t,q:a,q:b,tau:a\n0,1,2,3\n0.001,1,2,3\n", r"joints \['b'\] have no torque column"),
    ("t,q:a,tau:a,tau:b\n0,1,2,3\n0.001,1,2,3\n", r"tau:b'\] have no q:"),
    ("t,q:a,q:b,dq:a,tau:a,tau:b\n0,1,2,3,4,5\n0.001,1,2,3,4,5\n", r"dq is logged for some"),
    ("q:a,tau:a\n1,2\n", "no 't' column"),
    ("t,tau:a\n0,1\n", "no 'q:<joint>' column"),
    ("t,q:a,tau:a\n0,1,2\n0.001,abc,2\n", r"line 3, column 'q:a': 'abc' is not a number"),
    ("t,q:a,tau:a\n0,1,2\n", "1 sample"),
    ("t,q:a,q:a,tau:a\n0,1,1,2\n", "appears twice"),
]


@pytest.mark.parametrize("text, message", BAD_CSV, ids=[m for _, m in BAD_CSV])
def test_bad_csv_logs_are_one_clear_error_naming_the_problem(tmp_path, text, message):
    path = tmp_path / "log.csv"
    path.write_text(text)
    with pytest.raises(pinadapt.InputError, match=message) as err:
        read_log(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_bad_npz_logs_are_one_clear_error(tmp_path):
    path = tmp_path / "log.npz"
    np.savez(path, t=np.arange(3.0), q=np.zeros((3, 2)))
    with pytest.raises(pinadapt.InputError, match=r"missing arrays \['tau'\]"):
        read_log(path)
    np.savez(path, t=np.arange(3.0), q=np.zeros((3, 2)), tau=np.zeros((3, 3)))
    with pytest.raises(pinadapt.InputError, match=r"tau must have shape \(N, k\) = \(3, 2\)"):
        read_log(path)
    np.savez(path, t=np.arange(3.0), q=np.zeros((3, 2)), tau=np.zeros((3, 2)), joints=["a"])
    with pytest.raises(pinadapt.InputError, match="joints names 1 joints but q has 2"):
        read_log(path)
    names = np.array(["a", "b"], dtype=object)
    np.savez(path, t=np.arange(3.0), q=np.zeros((3, 2)), tau=np.zeros((3, 2)), joints=names)
    with pytest.raises(pinadapt.InputError, match="array of strings"):
        read_log(path)
    path.write_bytes(b"not a zip file")
    with pytest.raises(pinadapt.InputError, match="not a readable .npz"):
        read_log(path)
    with pytest.raises(pinadapt.InputError, match="no such log file"):
        read_log(tmp_path / "missing.npz")
    (tmp_path / "log.txt").write_text("t\n")
    with pytest.raises(pinadapt.InputError, match="must be a .npz or a .csv"):
        read_log(tmp_path / "log.txt")


def test_a_log_of_a_billion_rows_is_refused_from_its_header_without_reading_it(tmp_path):
    # An npz whose q claims 10^9 rows: the header alone says so (the data is not there).
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as archive:
        for name, shape in (("t", (10**9,)), ("q", (10**9, 7)), ("tau", (10**9, 7))):
            header = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                header, {"descr": "<f8", "fortran_order": False, "shape": shape}
            )
            archive.writestr(f"{name}.npy", header.getvalue())
    with pytest.raises(pinadapt.InputError, match="1,000,000,000 samples, more than"):
        read_log(path)


def test_a_csv_longer_than_the_limit_is_refused_before_it_is_parsed(tmp_path, monkeypatch):
    monkeypatch.setattr(log_format, "MAX_LOG_ROWS", 100)
    path = tmp_path / "long.csv"
    rows = "".join(f"{k * 1e-3},0,0\n" for k in range(101))
    path.write_text("t,q:a,tau:a\n" + rows + "this line is not numbers\n")
    with pytest.raises(pinadapt.InputError, match="more than 100 samples"):
        read_log(path)


def test_unknown_columns_are_ignored_with_one_warning(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("t,q:a,tau:a,temperature:a,status\n0,1,2,30,1\n0.001,1,2,30,1\n")
    with pytest.warns(LogWarning, match=r"\['temperature:a', 'status'\] ignored"):
        log = read_log(path)
    assert log.joints == ("a",)


def test_time_not_in_seconds_is_warned(tmp_path):
    log = small_log()
    log = RobotLog(log.t * 1e9, log.q, log.tau, log.joints)  # nanoseconds
    with pytest.warns(LogWarning, match="median time step"):
        read_log(write_log(log, tmp_path / "ns.npz"))


def test_a_failed_write_leaves_no_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    path = write_log(small_log(seed=1), tmp_path / "log.npz")
    before = path.read_bytes()

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savetxt", fail)
    with pytest.raises(OSError, match="No space"):
        write_log(small_log(seed=2), tmp_path / "log.csv")
    assert not (tmp_path / "log.csv").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["log.npz"]
    assert path.read_bytes() == before


def test_cleaning_merges_repeated_stamps_and_drops_repeated_samples():
    t = np.array([0.0, 0.001, 0.001, 0.002, 0.003, 0.004])
    q = np.array([[0.0], [1.0], [3.0], [4.0], [4.0], [5.0]])
    tau = np.array([[0.0], [2.0], [4.0], [6.0], [6.0], [7.0]])
    cleaned, report = clean(RobotLog(t, q, tau, ("a",)))
    assert (report.repeated_stamps, report.repeated_samples) == (1, 1)
    np.testing.assert_array_equal(cleaned.t, [0.0, 0.001, 0.002, 0.004])
    np.testing.assert_array_equal(cleaned.q[:, 0], [0.0, 2.0, 4.0, 5.0])  # mean of 1 and 3
    np.testing.assert_array_equal(cleaned.tau[:, 0], [0.0, 3.0, 6.0, 7.0])


def test_gaps_split_the_log_and_jitter_does_not():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.7e-3, 9e-3, 2000))
    assert len(split(t, gap_threshold(t, 10.0))) == 1  # 9 ms steps at 10 Hz: no gap
    t[1000:] += 0.5
    assert split(t, gap_threshold(t, 10.0)) == [(0, 1000), (1000, 2000)]


def test_smoothing_is_zero_phase_and_differentiates_a_known_motion():
    # q = sin(w t) sampled at jittered times: the filtered signals and their derivatives
    # match the exact ones, with no lag, well below the cut-off.
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.7e-3, 1.3e-3, 8000))
    w = 2 * np.pi * 0.8
    q = np.sin(w * t)[:, None] + rng.uniform(-1e-4, 1e-4, (len(t), 1))
    segment = smooth(t, q, None, q.copy(), Filtering(cutoff=10.0), rate=1000.0)
    inner = segment.inner()
    tt = segment.t[inner]
    np.testing.assert_allclose(segment.q[inner, 0], np.sin(w * tt), atol=2e-4)
    np.testing.assert_allclose(segment.dq[inner, 0], w * np.cos(w * tt), atol=5e-3 * w)
    np.testing.assert_allclose(segment.ddq[inner, 0], -(w**2) * np.sin(w * tt), atol=0.03 * w**2)
    # No phase lag: the filtered signal is not shifted (a lag of 1 ms would show as
    # an error of w * 1e-3 = 5e-3 in q).
    lag = np.polyfit(w * np.cos(w * tt), segment.q[inner, 0] - np.sin(w * tt), 1)[0]
    assert abs(lag) < 2e-5


def test_degrees_in_a_log_are_warned(ur5):
    from pinadapt.studies.log_matching import match

    t = np.arange(100) * 1e-3
    q = np.full((100, 6), 90.0)
    log = RobotLog(t, q, np.zeros((100, 6)), tuple(ur5.joint_names))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        match(ur5, log)
    assert any("look like degrees" in str(w.message) for w in caught)
