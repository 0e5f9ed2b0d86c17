import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import gammas, product_states, states, unitaries

from qgame import basis_state, final_state, outcome_probabilities, uniform_state
from qgame.gates import X, entangler, u1

C, D = u1(0.0), u1(np.pi)


def _reference(ua, ub, gamma, psi0):
    """ψ_f by explicit 4x4 products (paper Eq. finalstate)."""
    j = entangler(gamma)
    return j.conj().T @ np.kron(ua, ub) @ j @ psi0


def test_initial_states():
    np.testing.assert_array_equal(uniform_state(), [0.5] * 4)
    np.testing.assert_array_equal(basis_state("10"), [0, 0, 1, 0])
    np.testing.assert_array_equal(basis_state("01"), [0, 1, 0, 0])
    with pytest.raises(ValueError, match="psi0 label"):
        basis_state("2")


@given(unitaries(), unitaries(), gammas, states())
def test_closed_form_equals_4x4_products(ua, ub, gamma, psi0):
    np.testing.assert_allclose(
        final_state(ua, ub, gamma, psi0), _reference(ua, ub, gamma, psi0), atol=1e-12
    )


@given(unitaries(), unitaries(), gammas, states())
def test_probabilities_are_a_distribution(ua, ub, gamma, psi0):
    p = outcome_probabilities(ua, ub, gamma, psi0)
    assert p.shape == (2, 2)
    assert p.min() >= 0
    assert abs(p.sum() - 1) < 1e-12
    amp = final_state(ua, ub, gamma, psi0)
    np.testing.assert_allclose(p.ravel(), np.abs(amp) ** 2, atol=1e-15)


@given(unitaries(), unitaries(), product_states())
def test_gamma_zero_is_the_classical_product(ua, ub, qubits):
    a, b = qubits
    p = outcome_probabilities(ua, ub, 0.0, np.kron(a, b))
    np.testing.assert_allclose(
        p, np.outer(np.abs(ua @ a) ** 2, np.abs(ub @ b) ** 2), atol=1e-12
    )


@settings(max_examples=25)
@given(st.lists(st.tuples(unitaries(), unitaries(), gammas, states()), min_size=1))
def test_batched_equals_elementwise(rows):
    ua, ub, g, psi = (np.array(col) for col in zip(*rows, strict=True))
    batch = outcome_probabilities(ua, ub, g, psi)
    amps = final_state(ua, ub, g, psi)
    for n, row in enumerate(rows):
        np.testing.assert_allclose(batch[n], outcome_probabilities(*row), atol=1e-15)
        np.testing.assert_allclose(amps[n], final_state(*row), atol=1e-15)


def test_broadcast_and_chunked_batches():
    rng = np.random.default_rng(1)
    thetas = rng.uniform(0, np.pi, 10_000)
    g = np.linspace(0, np.pi / 2, 3)[:, None]
    p = outcome_probabilities(u1(thetas), u1(thetas[::-1]), g, uniform_state())
    assert p.shape == (3, 10_000, 2, 2)
    for i, k in ((0, 0), (2, 9_999), (1, 5_000)):
        expected = outcome_probabilities(
            u1(thetas[k]), u1(thetas[::-1][k]), g[i, 0], uniform_state()
        )
        np.testing.assert_allclose(p[i, k], expected, atol=1e-15)
    assert outcome_probabilities(u1(thetas[:0]), C, 0.0, uniform_state()).shape == (
        0,
        2,
        2,
    )


def test_fast_path_matches_validated_path():
    rng = np.random.default_rng(2)
    t = rng.uniform(0, np.pi, 100)
    g = rng.uniform(0, np.pi / 2, 100)
    a = outcome_probabilities(u1(t), u1(t[::-1]), g, basis_state("10"))
    b = outcome_probabilities(u1(t), u1(t[::-1]), g, basis_state("10"), validate=False)
    np.testing.assert_array_equal(a, b)


# Finding: classical strategies C = u1(0), D = u1(π) under the paper's J(γ).
@given(gammas)
def test_cc_and_dd_embed_for_every_gamma(gamma):
    psi0 = basis_state("00")
    np.testing.assert_allclose(
        outcome_probabilities(C, C, gamma, psi0), [[1, 0], [0, 0]], atol=1e-12
    )
    np.testing.assert_allclose(
        outcome_probabilities(D, D, gamma, psi0), [[0, 0], [0, 1]], atol=1e-12
    )


@given(gammas)
def test_cd_and_dc_embed_only_at_gamma_zero(gamma):
    psi0 = basis_state("00")
    c2, s2 = np.cos(gamma) ** 2, np.sin(gamma) ** 2
    np.testing.assert_allclose(
        outcome_probabilities(C, D, gamma, psi0), [[0, c2], [s2, 0]], atol=1e-12
    )
    np.testing.assert_allclose(
        outcome_probabilities(D, C, gamma, psi0), [[0, s2], [c2, 0]], atol=1e-12
    )


def test_cd_swaps_to_dc_at_full_entanglement():
    psi0 = basis_state("00")
    np.testing.assert_allclose(
        outcome_probabilities(C, D, np.pi / 2, psi0), [[0, 0], [1, 0]], atol=1e-12
    )


@given(gammas)
def test_sigma_x_as_defect_embeds_for_every_gamma(gamma):
    psi0 = basis_state("00")
    for j, a in enumerate((C, X)):
        for k, b in enumerate((C, X)):
            expected = np.zeros((2, 2))
            expected[j, k] = 1
            np.testing.assert_allclose(
                outcome_probabilities(a, b, gamma, psi0), expected, atol=1e-12
            )


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"ua": np.eye(3)}, ValueError, "ua must be a 2x2"),
        ({"ub": [[1, 1], [0, 1]]}, ValueError, "ub must be unitary"),
        ({"gamma": 2.0}, ValueError, r"gamma must lie in \[0, π/2\]"),
        ({"gamma": np.nan}, ValueError, "gamma must be finite"),
        ({"psi0": [1, 0, 0]}, ValueError, r"psi0 must have shape \(\.\.\., 4\)"),
        ({"psi0": [1, 1, 0, 0]}, ValueError, "psi0 must be normalised.*1e-09"),
        ({"psi0": [np.inf, 0, 0, 0]}, ValueError, "psi0 must be finite"),
        ({"psi0": "10"}, TypeError, "psi0"),
    ],
)
def test_bad_input(kwargs, exc, match):
    args = {"ua": C, "ub": D, "gamma": 0.3, "psi0": uniform_state()} | kwargs
    for fn in (final_state, outcome_probabilities):
        with pytest.raises(exc, match=match):
            fn(**args)


def test_incompatible_batch_shapes():
    with pytest.raises(ValueError):
        outcome_probabilities(u1(np.zeros(3)), u1(np.zeros(4)), 0.1, uniform_state())
