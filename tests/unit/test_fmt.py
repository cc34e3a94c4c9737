"""mavsim.fmt: the one number formatter of the text outputs, and its wrapped tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavsim.fmt import (
    format_interval,
    format_metric,
    format_number,
    metric_kind,
    render_table,
    widest_line,
)


@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("mission_success", "rate"),
        ("recognition_decision_error_lo", "rate"),
        ("plan_success", "rate"),
        ("fractional_gain", "rate"),
        ("energy_j_per_mav", "quantity"),
        ("energy_j/mav_theory", "quantity"),
        ("energy_wm_per_mav", "quantity"),
        ("distance_m", "quantity"),
        ("flight_time_s", "quantity"),
        ("time_s_hi", "quantity"),
        ("replications", "count"),
        ("m", "param"),
        ("p", "param"),
        ("seed", "param"),
        ("errors.recognition", "param"),
    ],
)
def test_metric_kind(name: str, kind: str) -> None:
    assert metric_kind(name) == kind


@pytest.mark.parametrize(
    ("value", "kind", "text"),
    [
        (0.00088931, "rate", "8.893e-04"),
        (0.916, "rate", "0.916"),
        (0.0083751, "rate", "0.008375"),
        (1.197772, "rate", "1.198"),
        (0.0, "rate", "0"),
        (1.0, "rate", "1"),
        (14140.4, "quantity", "14,140"),
        (111219.3, "quantity", "111,219"),
        (105.116, "quantity", "105.1"),
        (93.4371, "quantity", "93.44"),
        (477.6, "quantity", "477.6"),
        (95960, "count", "95,960"),
        (20210714, "param", "20210714"),
        (4380246304952815812, "param", "4380246304952815812"),
        (0.1, "param", "0.1"),
        (np.float64(0.25), "rate", "0.25"),
        (np.int64(12000), "count", "12,000"),
        (None, "rate", "-"),
        (math.nan, "quantity", "-"),
        (math.inf, "rate", "-"),
        (True, "rate", "yes"),
        ("fixed", "rate", "fixed"),
    ],
)
def test_format_number(value: object, kind: str, text: str) -> None:
    assert format_number(value, kind) == text  # type: ignore[arg-type]


def test_interval_in_the_metrics_digits() -> None:
    assert format_interval("energy_j_per_mav", 13800.2, 14500.9) == "[13,800, 14,501]"
    assert format_interval("segment_error", 0.0129, 0.02349) == "[0.0129, 0.02349]"
    assert format_interval("segment_error", None, 0.1) == ""
    assert format_metric("mission_success", 0.93749) == "0.9375"


def test_table_wraps_in_blocks_that_repeat_the_keys_and_keep_groups() -> None:
    rows = [{"cell": i, "a": 0.5, "a_lo": 0.4, "a_hi": 0.6, "b": 1.0, "b_lo": 0.9} for i in (0, 1)]
    cols = ["cell", "a", "a_lo", "a_hi", "b", "b_lo"]
    one = render_table(rows, cols, width=None)
    assert len(one.splitlines()) == 3
    narrow = render_table(rows, cols, width=22, groups=[["a", "a_lo", "a_hi"], ["b", "b_lo"]])
    blocks = narrow.split("\n\n")
    assert [b.splitlines()[0].split() for b in blocks] == [
        ["cell", "a", "a_lo", "a_hi"],
        ["cell", "b", "b_lo"],
    ]
    assert widest_line(narrow) <= 22
