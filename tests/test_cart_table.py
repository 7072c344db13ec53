"""The cart-table model and Wieber's prediction matrices against a forward roll of A, B, C."""

import numpy as np
import pytest

from controller_fmu.cart_table import CartTable


def roll(model: CartTable, x0: np.ndarray, jerks: np.ndarray) -> np.ndarray:
    """ZMPs p_{k+1}..p_{k+N} by stepping the discrete model."""
    x, zmps = x0.copy(), []
    for u in jerks:
        x = model.step(x, u)
        zmps.append(model.zmp(x))
    return np.array(zmps)


@pytest.mark.parametrize("horizon", [1, 2, 17, 100])
def test_prediction_matrices_match_forward_roll(horizon: int) -> None:
    model = CartTable()
    rng = np.random.default_rng(horizon)
    Px, Pu = model.prediction_matrices(horizon)
    for _ in range(5):
        x0 = rng.normal(size=3) * [0.05, 0.2, 1.0]
        jerks = rng.normal(size=horizon) * 5.0
        np.testing.assert_allclose(Px @ x0 + Pu @ jerks, roll(model, x0, jerks),
                                   rtol=0, atol=1e-12)


def test_paper_printed_matrices_fail_the_roll() -> None:
    """Eq. (2) prints A[2,2] = 0 and eq. (5) prints Mu without the −T·z/g term: both fail."""
    model = CartTable()
    T, N, h = model.sample_time, 10, model.com_height / model.gravity
    x0 = np.array([0.0, 0.1, 0.5])
    jerks = np.linspace(-3, 3, N)
    truth = roll(model, x0, jerks)
    j = np.arange(1, N + 1)
    d = j[:, None] - j[None, :]
    mu_printed = np.where(d >= 0, (1 + 3 * d + 3 * d * d) * T**3 / 6, 0.0)
    mx_printed = np.column_stack([np.ones(N), j * T, j * j * T * T / 2 - h])
    assert np.max(np.abs(mx_printed @ x0 + mu_printed @ jerks - truth)) > 1e-5
    A_printed = model.A.copy()
    A_printed[2, 2] = 0.0
    x = x0.copy()
    for u in jerks:
        x = A_printed @ x + model.B[:, 0] * u
    assert abs(model.zmp(x) - truth[-1]) > 1e-4


def test_cart_table_is_the_exact_zoh_discretisation() -> None:
    """A, B equal the matrix exponential of the continuous triple integrator."""
    from scipy.linalg import expm

    model = CartTable(sample_time=0.01)
    Ac = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]], dtype=float)
    E = expm(Ac * model.sample_time)
    np.testing.assert_allclose(E[:3, :3], model.A, atol=1e-15)
    np.testing.assert_allclose(E[:3, 3:], model.B, atol=1e-15)
