"""qgame's circuit against qiskit (`nox -s tests-qiskit`): the entangler is
qiskit's RXX gate and ψ_f equals qiskit's state vector."""

import numpy as np
from hypothesis import given, settings
from qiskit import QuantumCircuit
from qiskit.circuit.library import RXXGate, UnitaryGate
from qiskit.quantum_info import Operator, Statevector
from strategies import gammas, states, unitaries

from qgame import basis_state, final_state
from qgame.gates import GATES, entangler


def _qiskit(ua, ub, gamma, psi0):
    """ψ_f from qiskit; the EV is qubit 1 (qiskit orders qubits little-endian)."""
    qc = QuantumCircuit(2)
    qc.append(RXXGate(gamma), [0, 1])
    qc.append(UnitaryGate(ua), [1])
    qc.append(UnitaryGate(ub), [0])
    qc.append(RXXGate(-gamma), [0, 1])
    return Statevector(psi0).evolve(qc).data


@given(gammas)
def test_entangler_equals_qiskit_rxx(gamma):
    np.testing.assert_allclose(
        entangler(gamma), Operator(RXXGate(gamma)).data, atol=1e-12
    )


@settings(max_examples=50)
@given(unitaries(), unitaries(), gammas, states())
def test_agrees_with_qiskit_statevector(ua, ub, gamma, psi0):
    np.testing.assert_allclose(
        final_state(ua, ub, gamma, psi0), _qiskit(ua, ub, gamma, psi0), atol=1e-12
    )


def test_qiskit_cross_check_is_order_sensitive():
    # An asymmetric circuit: swapping the players' qubits changes the answer.
    ua, ub, psi0 = GATES["H"], GATES["I"], basis_state("01")
    ours = final_state(ua, ub, 0.4, psi0)
    np.testing.assert_allclose(ours, _qiskit(ua, ub, 0.4, psi0), atol=1e-12)
    assert not np.allclose(ours, _qiskit(ub, ua, 0.4, psi0))
