"""The check_* validation helpers: conversion, messages, and never mutating inputs."""

from __future__ import annotations

import contextlib
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from strive.core import (
    InputError,
    InputTypeError,
    ProtocolConformanceError,
    check_array,
    check_finite_float,
    check_in_range,
    check_int,
    check_option,
    check_positive,
    check_protocol,
)


def test_check_option_returns_value_and_lists_choices() -> None:
    assert check_option("local", "backend", ("local", "ray")) == "local"
    with pytest.raises(
        InputError, match=r"^detector must be one of 'perfect', 'realistic'; got 'x'$"
    ):
        check_option("x", "detector", ("perfect", "realistic"))


@pytest.mark.parametrize("value", [1, 2.5, np.float32(0.25), np.int64(3)])
def test_check_finite_float_accepts_reals(value: object) -> None:
    out = check_finite_float(value, "v")
    assert isinstance(out, float)
    assert out == float(value)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("value", "exc", "pattern"),
    [
        (True, InputTypeError, r"^v must be a real number; got True$"),
        ("1.0", InputTypeError, r"^v must be a real number; got '1\.0'$"),
        (None, InputTypeError, r"^v must be a real number; got None$"),
        (math.nan, InputError, r"^v must be finite; got nan$"),
        (math.inf, InputError, r"^v must be finite; got inf$"),
    ],
)
def test_check_finite_float_rejects(value: object, exc: type[Exception], pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        check_finite_float(value, "v")


def test_check_positive() -> None:
    assert check_positive(0.1, "resolution_m") == 0.1
    assert check_positive(0, "radius_m", allow_zero=True) == 0.0
    with pytest.raises(InputError, match=r"^resolution_m must be > 0; got 0\.0$"):
        check_positive(0, "resolution_m")
    with pytest.raises(InputError, match=r"^radius_m must be >= 0; got -1\.0$"):
        check_positive(-1, "radius_m", allow_zero=True)


def test_check_in_range_is_closed() -> None:
    assert check_in_range(0.0, "p", 0.0, 1.0) == 0.0
    assert check_in_range(1.0, "p", 0.0, 1.0) == 1.0
    with pytest.raises(InputError, match=r"^p must be in \[0\.0, 1\.0\]; got -0\.5$"):
        check_in_range(-0.5, "p", 0.0, 1.0)


def test_check_int() -> None:
    assert check_int(np.int32(4), "n") == 4
    assert type(check_int(np.int32(4), "n")) is int
    with pytest.raises(InputTypeError, match=r"^n must be an integer; got False$"):
        check_int(False, "n")
    with pytest.raises(InputTypeError, match=r"^n must be an integer; got 3\.0$"):
        check_int(3.0, "n")
    with pytest.raises(InputError, match=r"^n must be >= 1; got 0$"):
        check_int(0, "n", minimum=1)


def test_check_array_shape_ndim_dtype_messages() -> None:
    with pytest.raises(
        InputError, match=r"^depth must have 2 dimensions; got array of shape \(3,\)"
    ):
        check_array([1.0, 2.0, 3.0], "depth", ndim=2)
    with pytest.raises(
        InputError, match=r"^xy must have 1 or 2 dimensions; got array of shape \(\)"
    ):
        check_array(1.0, "xy", ndim=(1, 2))
    with pytest.raises(
        InputError, match=r"^points must have shape \(\*, 3\); got array of shape \(4, 2\)"
    ):
        check_array(np.zeros((4, 2)), "points", shape=(None, 3))
    with pytest.raises(
        InputTypeError,
        match=r"^mask must be a boolean array; got array of shape \(2,\) and dtype int64$",
    ):
        check_array(np.array([0, 1], dtype=np.int64), "mask", dtype=bool)
    with pytest.raises(
        InputTypeError, match=r"^labels must be a numeric array; got an object array$"
    ):
        check_array(np.array(["a", None], dtype=object), "labels")
    with pytest.raises(
        InputError, match=r"^depth must contain only finite values; got NaN or inf$"
    ):
        check_array([1.0, np.nan], "depth", finite=True)


def test_check_array_accepts_shape_wildcards_and_converts() -> None:
    out = check_array([[1, 2, 3]], "points", shape=(None, 3), dtype=np.float64)
    assert out.dtype == np.float64
    assert out.tolist() == [[1.0, 2.0, 3.0]]


def test_check_array_copy_and_view_semantics() -> None:
    a = np.arange(6.0).reshape(2, 3)
    assert np.shares_memory(check_array(a, "a"), a)
    c = check_array(a, "a", copy=True)
    assert not np.shares_memory(c, a)
    c[0, 0] = 99.0
    assert a[0, 0] == 0.0


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=1, max_size=20))
def test_check_array_never_mutates_input(values: list[float]) -> None:
    a = np.array(values, dtype=np.float64)
    before = a.copy()
    with contextlib.suppress(InputError):
        check_array(a, "a", ndim=1, dtype=np.float32, finite=True)
    np.testing.assert_array_equal(a, before)


def test_check_protocol_names_every_missing_member() -> None:
    class Half:
        def observe(self) -> None: ...

    check_protocol(Half(), "robot", ["observe"], "Robot")
    with pytest.raises(
        ProtocolConformanceError,
        match=r"^robot does not implement the Robot protocol: missing 'act', 'reset'$",
    ):
        check_protocol(Half(), "robot", ["observe", "act", "reset"], "Robot")


def test_long_values_are_abbreviated_in_messages() -> None:
    with pytest.raises(InputError, match=r"got 'x{56}\.\.\.$"):
        check_option("x" * 200, "name", ("a",))
