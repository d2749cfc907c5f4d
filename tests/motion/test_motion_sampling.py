"""Rows and quaternions at fractional frame indices (motion/pose.py), against plain loops."""

import numpy as np
import pytest

from morph_app.motion.pose import sample_quats, sample_rows
from morph_app.motion.rotations import slerp


def _rows_by_loop(values, x, cyclic):
    n = len(values)
    out = []
    for xi in x:
        if cyclic:
            xi = xi % n
            i0 = int(np.floor(xi))
            out.append((1 - (xi - i0)) * values[i0 % n] + (xi - i0) * values[(i0 + 1) % n])
        else:
            xi = min(max(xi, 0.0), n - 1)
            i0 = min(int(np.floor(xi)), n - 2)
            out.append((1 - (xi - i0)) * values[i0] + (xi - i0) * values[i0 + 1])
    return np.array(out)


@pytest.mark.parametrize("cyclic", [False, True])
def test_rows_interpolate_linearly_between_frames(cyclic):
    rng = np.random.default_rng(4)
    values = rng.normal(size=(7, 3, 2))
    x = np.array([-1.0, 0.0, 0.25, 3.5, 5.999, 6.0, 6.5, 9.75])
    np.testing.assert_allclose(sample_rows(values, x, cyclic), _rows_by_loop(values, x, cyclic),
                               atol=1e-12)


def test_integer_indices_give_the_frames_and_cyclic_wraps():
    values = np.arange(12.0).reshape(6, 2)
    np.testing.assert_array_equal(sample_rows(values, np.arange(6.0)), values)
    np.testing.assert_allclose(sample_rows(values, [5.5], cyclic=True)[0],
                               0.5 * (values[5] + values[0]))


@pytest.mark.parametrize("cyclic", [False, True])
def test_quaternions_slerp_between_the_same_frames(cyclic):
    rng = np.random.default_rng(5)
    q = rng.normal(size=(5, 3, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    x = np.array([0.0, 1.3, 3.99, 4.0, 4.6, -0.5])
    got = sample_quats(q, x, cyclic)
    for k, xi in enumerate(x):
        n = len(q)
        if cyclic:
            xi = xi % n
            i0, i1 = int(np.floor(xi)), (int(np.floor(xi)) + 1) % n
        else:
            xi = min(max(xi, 0.0), n - 1)
            i0 = min(int(np.floor(xi)), n - 2)
            i1 = i0 + 1
        want = slerp(q[i0], q[i1], np.full(1, xi - i0))
        np.testing.assert_allclose(got[k], want, atol=1e-12)
