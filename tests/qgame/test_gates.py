import numpy as np
import pytest
from hypothesis import given
from strategies import angles, gammas, phis, thetas

from qgame import gates
from qgame.gates import GATES, H, I, X, Y, Z, entangler, ewl, su2, u1

XX = np.kron(X, X)


def _is_unitary(u, tol=1e-12):
    eye = np.eye(u.shape[-1])
    return np.abs(u @ np.conj(np.swapaxes(u, -1, -2)) - eye).max() < tol


def _expm_hermitian(gamma, herm):
    """exp(-i γ/2 herm) through the eigen-decomposition of a Hermitian matrix."""
    w, v = np.linalg.eigh(herm)
    return v @ np.diag(np.exp(-0.5j * gamma * w)) @ v.conj().T


def test_gate_constants():
    assert list(GATES) == ["I", "X", "Y", "Z", "H"]
    assert all(g.shape == (2, 2) and g.dtype == np.complex128 for g in GATES.values())
    np.testing.assert_array_equal(X @ X, I)
    np.testing.assert_array_equal(Y, [[0, -1j], [1j, 0]])
    np.testing.assert_array_equal(Z, np.diag([1, -1]))
    np.testing.assert_allclose(H @ H, I, atol=1e-15)
    np.testing.assert_allclose(H * np.sqrt(2), [[1, 1], [1, -1]], atol=1e-15)
    with pytest.raises(ValueError):
        X[0, 0] = 2


def test_u1_is_not_sigma_x_at_pi():
    np.testing.assert_allclose(u1(np.pi), [[0, 1], [-1, 0]], atol=1e-15)
    assert not np.allclose(u1(np.pi), X)
    np.testing.assert_array_equal(u1(0.0), I)


def test_ewl_special_points():
    np.testing.assert_allclose(ewl(0.0, np.pi / 2), np.diag([1j, -1j]), atol=1e-15)
    np.testing.assert_allclose(ewl(np.pi, 0.0), u1(np.pi), atol=1e-15)
    np.testing.assert_allclose(ewl(0.7, 0.0), u1(0.7), atol=1e-15)


def test_su2_flitney_abbott_form():
    np.testing.assert_allclose(su2(0.0, 0.0, 0.0), I, atol=1e-15)
    np.testing.assert_allclose(su2(np.pi, 0.0, 0.0), 1j * X, atol=1e-15)
    np.testing.assert_allclose(su2(np.pi, 0.0, -np.pi / 2), 1j * Y, atol=1e-15)
    np.testing.assert_allclose(su2(0.0, np.pi / 2, 0.0), 1j * Z, atol=1e-15)


@given(thetas, phis, angles, angles)
def test_every_operator_is_unitary(theta, phi, alpha, beta):
    for u in (u1(theta), ewl(theta, phi), su2(theta, alpha, beta)):
        assert _is_unitary(u)
    assert abs(np.linalg.det(su2(theta, alpha, beta)) - 1) < 1e-12


@given(gammas)
def test_entangler_unitary_and_equals_matrix_exponential(gamma):
    j = entangler(gamma)
    np.testing.assert_allclose(j.conj().T @ j, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(j, _expm_hermitian(gamma, XX), atol=1e-12)


def test_entangler_closed_form_entries():
    g = 0.9
    c, s = np.cos(g / 2), np.sin(g / 2)
    expected = np.array(
        [[c, 0, 0, -1j * s], [0, c, -1j * s, 0], [0, -1j * s, c, 0], [-1j * s, 0, 0, c]]
    )
    np.testing.assert_allclose(entangler(g), expected, atol=1e-15)
    np.testing.assert_allclose(entangler(g).conj().T, expected.conj().T, atol=1e-15)


def test_broadcasting_shapes_and_values():
    t = np.linspace(0, np.pi, 7)
    p = np.linspace(0, np.pi / 2, 3)[:, None]
    assert u1(t).shape == (7, 2, 2)
    assert ewl(t, p).shape == (3, 7, 2, 2)
    assert su2(t, 0.1, p).shape == (3, 7, 2, 2)
    assert entangler(np.zeros((2, 3))).shape == (2, 3, 4, 4)
    batched = ewl(t, p)
    np.testing.assert_array_equal(batched[2, 4], ewl(t[4], p[2, 0]))


@pytest.mark.parametrize(
    ("call", "param", "allowed"),
    [
        (lambda: u1(-0.1), "theta", "[0, π]"),
        (lambda: u1(np.pi + 1e-9), "theta", "[0, π]"),
        (lambda: ewl(0.5, 2.0), "phi", "[0, π/2]"),
        (lambda: entangler(1.6), "gamma", "[0, π/2]"),
        (lambda: entangler([0.1, -0.2]), "gamma", "[0, π/2]"),
        (lambda: su2(0.5, 4.0, 0.0), "alpha", "[-π, π]"),
        (lambda: su2(0.5, 0.0, -4.0), "beta", "[-π, π]"),
    ],
)
def test_out_of_range_is_named(call, param, allowed):
    with pytest.raises(ValueError, match=param) as info:
        call()
    assert allowed in str(info.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_rejected(bad):
    for call, param in ((u1, "theta"), (entangler, "gamma")):
        with pytest.raises(ValueError, match=f"{param} must be finite"):
            call(bad)
    with pytest.raises(ValueError, match="phi must be finite"):
        ewl(0.1, bad)


def test_non_real_rejected():
    with pytest.raises(TypeError, match="theta"):
        u1("pi")
    with pytest.raises(TypeError, match="gamma"):
        entangler(0.1 + 0.2j)


def test_check_unitary():
    assert gates.check_unitary("u", u1(0.3)).shape == (2, 2)
    with pytest.raises(ValueError, match="ua must be unitary"):
        gates.check_unitary("ua", [[1, 1], [0, 1]])
    with pytest.raises(ValueError, match=r"ua must be a 2x2"):
        gates.check_unitary("ua", np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        gates.check_unitary("ua", [[np.nan, 0], [0, 1]])
    with pytest.raises(TypeError, match="ua"):
        gates.check_unitary("ua", [["a", "b"], ["c", "d"]])


def test_gate_lookup():
    assert gates.gate("Z") is Z
    with pytest.raises(ValueError, match="gate must be one of"):
        gates.gate("S")
    with pytest.raises(TypeError):
        gates.gate(3)
