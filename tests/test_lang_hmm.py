"""The 50-step hidden Markov model of specs/examples (index arithmetic, and the same as a time template)
answers filtering, smoothing and most-probable-path questions as a plain numpy forward-backward and Viterbi."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT

import bprog

T = 50
STATES, SYMBOLS = ("s0", "s1", "s2"), ("a", "b")
PRIOR = np.array([0.5, 0.3, 0.2])
MOVE = np.array([[0.8, 0.15, 0.05], [0.1, 0.7, 0.2], [0.25, 0.25, 0.5]])  # MOVE[previous, next]
EMIT = np.array([[0.9, 0.1], [0.4, 0.6], [0.05, 0.95]])  # EMIT[state, symbol]
SPECS = ["hmm.yaml", "hmm_time.yaml"]


def observations(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 2, size=T)


def forward_backward(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Filtered P(X_t | y_0..t) and smoothed P(X_t | y_0..T-1), one row a step (scaled, in probabilities)."""
    alpha = np.zeros((T, 3))
    alpha[0] = PRIOR * EMIT[:, y[0]]
    alpha[0] /= alpha[0].sum()
    for t in range(1, T):
        alpha[t] = (alpha[t - 1] @ MOVE) * EMIT[:, y[t]]
        alpha[t] /= alpha[t].sum()
    beta = np.ones((T, 3))
    for t in range(T - 2, -1, -1):
        beta[t] = MOVE @ (EMIT[:, y[t + 1]] * beta[t + 1])
        beta[t] /= beta[t].sum()
    smooth = alpha * beta
    return alpha, smooth / smooth.sum(axis=1, keepdims=True)


def viterbi(y: np.ndarray) -> tuple[list[int], float]:
    """The most probable path and log P(path, y)."""
    delta = np.log(PRIOR) + np.log(EMIT[:, y[0]])
    back = np.zeros((T, 3), dtype=int)
    for t in range(1, T):
        scores = delta[:, None] + np.log(MOVE)
        back[t] = scores.argmax(axis=0)
        delta = scores.max(axis=0) + np.log(EMIT[:, y[t]])
    path = [int(delta.argmax())]
    for t in range(T - 1, 0, -1):
        path.append(int(back[t][path[-1]]))
    return path[::-1], float(delta.max())


def log_evidence(y: np.ndarray) -> float:
    alpha, log_z = PRIOR * EMIT[:, y[0]], 0.0
    for t in range(1, T + 1):
        log_z += np.log(alpha.sum())
        alpha = alpha / alpha.sum()
        if t < T:
            alpha = (alpha @ MOVE) * EMIT[:, y[t]]
    return log_z


def evidence(y: np.ndarray, upto: int = T - 1) -> dict[str, str]:
    return {f"Y{t}": SYMBOLS[y[t]] for t in range(upto + 1)}


@pytest.fixture(scope="module", params=SPECS)
def hmm(request) -> bprog.Program:
    return bprog.load(ROOT / "specs" / "examples" / request.param)


def test_the_spec_is_short_and_unrolls_to_the_chain(hmm):
    assert len((ROOT / "specs" / "examples" / "hmm.yaml").read_text().splitlines()) <= 30
    assert len(hmm.variables) == 2 * T and len(hmm.terms) == 2 * T
    assert hmm.term_for("X0").scope.text() == "P(X0)"
    assert hmm.term_for("X17").scope.text() == "P(X17 | X16)" and hmm.term_for("Y49").scope.text() == "P(Y49 | X49)"
    # the tables are the numbers above, read in the order the spec writes them
    assert np.allclose(np.exp(hmm.term_for("X0").log_table), PRIOR, atol=1e-15)
    for t in (1, 25, T - 1):
        assert np.allclose(np.exp(hmm.term_for(f"X{t}").log_table), MOVE.T, atol=1e-15)  # axes: X_t, X_t-1
    for t in (0, 33, T - 1):
        assert np.allclose(np.exp(hmm.term_for(f"Y{t}").log_table), EMIT.T, atol=1e-15)  # axes: Y_t, X_t


@pytest.mark.parametrize("seed", [0, 1])
def test_filtering_and_smoothing_equal_forward_backward(hmm, seed):
    y = observations(seed)
    filtered, smoothed = forward_backward(y)
    for t in range(T):
        got = hmm.ask(f"P(X[{t}] | Y[0..{t}])", **evidence(y, t))
        assert np.allclose(got.probs, filtered[t], rtol=0, atol=1e-9), t
        got = hmm.ask(f"P(X[{t}] | Y[0..T-1])", **evidence(y))
        assert np.allclose(got.probs, smoothed[t], rtol=0, atol=1e-9), t
    last = hmm.ask("filter", **evidence(y))  # the spec's named question, P(X[T-1] | Y[0..T-1])
    assert np.allclose(last.probs, filtered[T - 1], rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_most_probable_path_is_viterbis(hmm, seed):
    y = observations(seed)
    path, log_joint = viterbi(y)
    q = hmm.question([f"X{t}" for t in range(T)], [f"Y{t}" for t in range(T)], tabulate=False)
    best = q.best(**evidence(y))
    assert [best.values[f"X{t}"] for t in range(T)] == [STATES[s] for s in path]
    assert abs(best.log_p - (log_joint - log_evidence(y))) < 1e-9


def test_a_path_question_text_with_ranges_names_every_step(hmm):
    parsed = hmm.parse("P(X[0..T-1] | Y[0..T-1])")
    assert parsed.search == tuple(f"X{t}" for t in range(T))
    assert parsed.known_names == tuple(f"Y{t}" for t in range(T))
