# SPDX-License-Identifier: Apache-2.0
"""The run log: rows written in place into growing float blocks, saved and loaded unchanged."""

import numpy as np
import pytest

from wbc.app.log import TickLog, load_log


def _row(k: int) -> dict:
    return {"time_s": 0.001 * k, "q": np.arange(3.0) + k, "forces": np.full((2, 3), float(k)),
            "qp_failed": k % 2 == 0, "gait_step": k // 3, "m_pend": np.array([np.nan, k])}


def test_rows_come_out_as_float_arrays_across_blocks():
    log = TickLog(expected_rows=3)  # the first block is full after 3 rows: the log must grow
    rows = [_row(k) for k in range(TickLog.MIN_BLOCK_ROWS + 10)]
    for row in rows:
        log.append(row)
    arrays = log.arrays()
    assert log.n_rows == len(rows)
    assert list(arrays) == list(rows[0])
    for key, column in arrays.items():
        assert column.dtype == np.float64, key
        np.testing.assert_array_equal(column, np.array([np.asarray(r[key], float) for r in rows]))
    assert arrays["qp_failed"][:4].tolist() == [1.0, 0.0, 1.0, 0.0]  # booleans become floats
    assert arrays["gait_step"][-1] == (len(rows) - 1) // 3
    assert arrays["forces"].shape == (len(rows), 2, 3)


def test_a_row_is_copied_when_appended_and_the_columns_are_read_only():
    log = TickLog()
    row = _row(1)
    log.append(row)
    row["q"][:] = -1.0  # the caller reuses its array: the log keeps what it was given
    arrays = log.arrays()
    np.testing.assert_array_equal(arrays["q"][0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        arrays["q"][0, 0] = 5.0
    log.append(_row(2))  # appending after arrays() goes on
    assert log.arrays()["q"].shape == (2, 3)


def test_rows_with_other_keys_or_shapes_are_refused_naming_the_key():
    log = TickLog()
    log.append(_row(0))
    with pytest.raises(KeyError, match="gait_step"):
        log.append({k: v for k, v in _row(1).items() if k != "gait_step"})
    bad = _row(1)
    bad["m_pend"] = np.nan  # a scalar would broadcast into the (2,) row
    with pytest.raises(ValueError, match=r"m_pend has shape \(\)"):
        log.append(bad)
    bad = _row(1)
    bad["q"] = np.zeros(4)
    with pytest.raises(ValueError, match=r"q has shape \(4,\)"):
        log.append(bad)
    bad = _row(1)
    bad["time_s"] = "soon"
    with pytest.raises(ValueError, match="time_s='soon'"):
        log.append(bad)
    assert log.n_rows == 1
    log.append(_row(1))
    assert log.arrays()["time_s"].tolist() == [0.0, 0.001]


def test_save_and_load_keep_keys_values_and_units(tmp_path):
    log = TickLog()
    log.units["time_s"] = "s"
    for k in range(5):
        log.append(_row(k))
    log.save(tmp_path / "log.npz")
    loaded, units = load_log(tmp_path / "log.npz")
    assert units == {"time_s": "s"}
    arrays = log.arrays()
    assert loaded.keys() == arrays.keys()
    for key in arrays:
        np.testing.assert_array_equal(loaded[key], arrays[key])
        assert loaded[key].dtype == np.float64


def test_a_list_of_the_right_length_is_a_row_value_like_an_array():
    log = TickLog()
    log.append({"a": np.zeros(3), "b": 1.0})
    log.append({"a": [1.0, 2.0, 3.0], "b": 2})
    np.testing.assert_array_equal(log.arrays()["a"], [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
