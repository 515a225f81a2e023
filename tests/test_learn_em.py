"""EM through missing cells and latent variables, checked against closed forms, an independent enumerator
and pyAgrum's EM; every run's trace is checked never to go down."""

from __future__ import annotations

import importlib
import itertools

import numpy as np
import pytest

import bprog
from conftest import SPECS
from bprog.learn.em import EMSettings, em

NETWORK = (SPECS / "examples" / "seven.yaml").read_text()
NAMES = "ABCDEFG"


def learnable(prior: str = "none") -> bprog.Program:
    """The network with every term to learn (same structure)."""
    lines = NETWORK.split("forms:")[0] + "forms:\n"
    truth = bprog.read_spec(NETWORK)
    for form in truth.terms:
        lines += f"  {form.scope.text()}: {{learn: {{form: table, prior: {prior}}}}}\n"
    return bprog.read_spec(lines)


def sampled(rows: int, seed: int, missing: float) -> dict[str, np.ndarray]:
    """Rows drawn from the network, each cell blanked with probability ``missing`` (at random)."""
    rng = np.random.default_rng(seed)
    drawn = bprog.read_spec(NETWORK).sample(rows, rng)
    columns = {n: np.asarray(drawn[n], dtype=object) for n in NAMES}
    for name in NAMES:
        columns[name][rng.random(rows) < missing] = ""
    return columns


def observed_loglik(program: bprog.Program, columns: dict[str, np.ndarray]) -> float:
    """sum over rows of log P(observed cells), by enumerating the joint from the forms' tables (no engine)."""
    variables = [program.variable(n) for n in NAMES]
    joint = np.zeros([v.card for v in variables])
    for form in program.terms:
        axes = [NAMES.index(n) for n in form.scope.names]
        shape = [1] * len(NAMES)
        for a, v in zip(axes, form.scope.variables):
            shape[a] = v.card
        order = np.argsort(axes)
        joint = joint + np.transpose(form.log_table, order).reshape(shape)
    total = 0.0
    for row in zip(*(columns[n] for n in NAMES)):
        index = tuple(slice(None) if value == "" else v.index(value) for v, value in zip(variables, row))
        picked = joint[index]
        top = picked.max()
        total += top + np.log(np.exp(picked - top).sum())
    return total


def climbs(result) -> None:
    """Every restart's objective never goes down from one iteration to the next."""
    for restart in {r for r, *_ in result.trace}:
        values = [objective for r, _, _, objective in result.trace if r == restart]
        steps = np.diff(values)
        assert (steps >= -1e-9 * abs(values[0])).all(), (restart, steps.min())


def test_em_on_complete_data_is_the_closed_form_in_one_iteration():
    columns = sampled(600, seed=3, missing=0.0)
    for prior in ("none", "laplace"):
        program = learnable(prior)
        closed = bprog.learn(program, columns)
        result = em(program, columns)
        climbs(result)
        assert (result.summary.iterations, result.summary.converged, result.summary.missing) == (1, True, 0)
        for a, b in zip(closed.terms, result.program.terms):
            np.testing.assert_allclose(b.probs, a.probs, rtol=0, atol=1e-12)
        assert result.summary.loglik == pytest.approx(bprog.score(closed, columns).loglik, rel=1e-12)


@pytest.mark.parametrize("rows", [400, pytest.param(4000, marks=pytest.mark.slow)])  # pyAgrum's EM: ~10 s at 4000
def test_em_matches_or_beats_pyagrums_em_on_a_seven_variable_network(tmp_path, rows):
    gum = pytest.importorskip("pyagrum", reason="needs the optional extra: pip install 'bprog[interop]'")
    columns = sampled(rows, seed=7, missing=0.2)
    program = learnable("none")
    result = em(program, columns, settings=EMSettings(tol=1e-12))
    climbs(result)
    ours = observed_loglik(result.program, columns)
    assert ours == pytest.approx(result.summary.loglik, rel=1e-10)  # the engine's and the enumerator's agree
    csv = tmp_path / "rows.csv"
    csv.write_text(",".join(NAMES) + "\n" + "".join(",".join(v or "?" for v in row) + "\n"
                                                   for row in zip(*(columns[n] for n in NAMES))))
    template = bprog.to_pyagrum(bprog.read_spec(NETWORK))
    learner = gum.BNLearner(str(csv), template, ["?"])
    learner.setNumberOfThreads(1)  # the machine is shared
    learner.useEM(1e-6)
    learner.useNoPrior()
    theirs_bn = learner.learnParameters(template.dag())
    gum.saveBN(theirs_bn, str(tmp_path / "theirs.bif"))
    theirs = observed_loglik(bprog.load_any(tmp_path / "theirs.bif"), columns)
    assert ours >= theirs - 1e-6, (ours, theirs)


def test_missing_cells_of_every_row_pattern_are_counted_as_their_posterior():
    """Two rows, one missing cell each: the expected counts are the posterior weights, worked by hand."""
    spec = """
variables: {X: [x0, x1], Y: [y0, y1]}
decomposition: [P(X), P(Y | X)]
forms:
  P(X): {learn: {form: table, prior: none}}
  P(Y | X): {learn: {form: table, prior: none}}
"""
    program = bprog.read_spec(spec)
    columns = {"X": np.array(["x0", "x1", "x0", "NA"], dtype=object), "Y": np.array(["y0", "y1", "?", "y0"])}
    result = em(program, columns, settings=EMSettings(iterations=1, tol=0))
    # from uniform tables: the row (x0, ?) counts Y half y0, half y1; the row (?, y0) counts X half each
    np.testing.assert_allclose(result.program.terms[0].probs, [(2 + .5) / 4, (1 + .5) / 4])
    np.testing.assert_allclose(result.program.terms[1].probs, [[(1 + .5 + .5) / 2.5, .5 / 2.5],
                                                               [.5 / 1.5, 1 / 1.5]])
    comment = result.program.terms[1].comment
    assert "by EM (2 missing cells): 1 iterations" in comment and "not converged" in comment
    assert "samples per cell, over X = x0, x1: 2.5 1.5" in comment


LATENT = """
variables: {H: [h0, h1], Y1: [0, 1], Y2: [0, 1], Y3: [0, 1], Y4: [0, 1], Y5: [0, 1], Y6: [0, 1]}
decomposition: [P(H), P(Y1 | H), P(Y2 | H), P(Y3 | H), P(Y4 | H), P(Y5 | H), P(Y6 | H)]
forms:
  P(H): {learn: {form: table, prior: none}}
FORMS
learn: {latent: [H]}
"""
TRUTH = np.array([[0.9, 0.8, 0.2, 0.7, 0.1, 0.6], [0.2, 0.3, 0.85, 0.1, 0.7, 0.3]])  # P(Yi = 1 | H)


def latent_rows(rows: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    hidden = rng.random(rows) < 0.4
    return {f"Y{i + 1}": (rng.random(rows) < TRUTH[hidden.astype(int), i]).astype(int) for i in range(6)}


def latent_program() -> bprog.Program:
    forms = "".join(f"  P(Y{i} | H): {{learn: {{form: table, prior: none}}}}\n" for i in range(1, 7))
    return bprog.read_spec(LATENT.replace("FORMS\n", forms))


def test_a_latent_class_model_is_learned_up_to_a_relabelling():
    result = em(latent_program(), latent_rows(20000, seed=11), settings=EMSettings(restarts=5, seed=1, tol=1e-8))
    climbs(result)
    learned = np.array([result.program.terms[i].probs[:, 1] for i in range(1, 7)]).T  # (H, child)
    error = min(np.abs(learned - TRUTH).max(), np.abs(learned[::-1] - TRUTH).max())
    assert error < 0.03, learned
    assert sorted(result.program.terms[0].probs) == pytest.approx([0.4, 0.6], abs=0.03)
    assert {r for r, *_ in result.trace} == set(range(5))
    assert result.summary.latent == ("H",) and result.summary.converged


def test_workers_give_the_serial_run_to_the_bit():
    from bprog.scale.executors import LocalExecutor

    rows = latent_rows(3000, seed=5)
    settings = EMSettings(restarts=2, seed=4, iterations=8, tol=0, chunk_rows=700)
    serial = em(latent_program(), rows, settings=settings)
    with LocalExecutor(2) as workers:
        parallel = em(latent_program(), rows, settings=settings, executor=workers)
    assert serial.trace == parallel.trace
    climbs(serial)
    for a, b in zip(serial.program.terms, parallel.program.terms):
        assert np.array_equal(a.probs, b.probs)
    other_seed = em(latent_program(), rows, settings=EMSettings(restarts=2, seed=5, iterations=8, tol=0))
    assert other_seed.trace != serial.trace


GAUSSIAN = """
variables:
  X: {range: [0, 12]}
  Y: {range: [0, 12]}
decomposition: [P(X Y)]
forms:
  P(X Y): {learn: {form: gaussian, min_sd: 0.1}}
"""


def numpy_gaussian_em(x: np.ndarray, y: np.ndarray, iterations: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """EM on the discretised 2-D gaussian, written out: the posterior of a missing coordinate over its grid
    from the normal density at the grid points (normalised), then the weighted mean and covariance."""
    grid = np.arange(13.0)
    mean, cov = np.array([6.0, 6.0]), np.diag([(1000 * 13.0) ** 2] * 2)  # bprog's start: every cell unseen
    history = []
    for _ in range(iterations):
        points, weights = [], []
        prec = np.linalg.inv(cov)
        for xi, yi in zip(x, y):
            if np.isnan(xi) or np.isnan(yi):
                xs = grid if np.isnan(xi) else np.full(13, xi)
                ys = grid if np.isnan(yi) else np.full(13, yi)
                if np.isnan(xi) and np.isnan(yi):
                    xs, ys = np.repeat(grid, 13), np.tile(grid, 13)
                d = np.stack([xs, ys], 1) - mean
                log_w = -0.5 * np.einsum("na,ab,nb->n", d, prec, d)
                w = np.exp(log_w - log_w.max())
                points.append(np.stack([xs, ys], 1))
                weights.append(w / w.sum())
            else:
                points.append(np.array([[xi, yi]]))
                weights.append(np.array([1.0]))
        p, w = np.concatenate(points), np.concatenate(weights)
        mean = (w[:, None] * p).sum(0) / w.sum()
        d = p - mean
        cov = np.einsum("n,na,nb->ab", w, d, d) / w.sum()
        history.append((mean, cov))
    return history


def test_gaussian_em_reaches_the_fixed_point_numpy_computes():
    rng = np.random.default_rng(2)
    xy = np.clip(np.rint(rng.multivariate_normal([5, 7], [[4, 2.4], [2.4, 3]], size=300)), 0, 12)
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    x[rng.random(300) < 0.25] = np.nan
    y[rng.random(300) < 0.25] = np.nan
    history = numpy_gaussian_em(x, y, 60)
    (mean, cov), (before, _) = history[-1], history[-2]
    assert np.abs(mean - before).max() < 1e-12  # numpy's iteration is at its fixed point
    result = em(bprog.read_spec(GAUSSIAN), {"X": x, "Y": y}, settings=EMSettings(iterations=60, tol=0))
    form = result.program.terms[0]
    np.testing.assert_allclose(form.mean, mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose(form.cov, cov, rtol=0, atol=1e-9)


def test_bad_settings_are_refused_before_any_work():
    program = latent_program()
    rows = latent_rows(10, seed=1)
    with pytest.raises(bprog.DataError, match="latent 'Z' is not a variable of program"):
        em(program, rows, settings=EMSettings(latent=("Z",)))
    with pytest.raises(bprog.DataError, match="restarts must be a whole number >= 1"):
        EMSettings(restarts=0)
    with pytest.raises(bprog.DataError, match=r"missing column 'Y1' \(needed by P\(Y1 \| H\); --term learns the other terms without it\)"):
        em(program, {k: v for k, v in rows.items() if k != "Y1"}, settings=EMSettings(latent=("H",)))
    every = {k: np.array([""] * 10) for k in rows}
    with pytest.raises(bprog.DataError, match="every cell of Y1, Y2, Y3, Y4, Y5, Y6 is missing in every row"):
        bprog.learn(program, every, missing="em")


def test_learn_takes_missing_em_and_the_spec_latent_section():
    program = latent_program()
    assert program.extras["learn"] == {"latent": ["H"]}
    learned = bprog.learn(program, latent_rows(400, seed=3), missing="em", seed=2, iterations=30)
    assert "latent H" in learned.terms[1].comment
    with pytest.raises(bprog.DataError, match="missing must be one of error, em"):
        bprog.learn(program, latent_rows(10, seed=3), missing="drop")
    with pytest.raises(bprog.DataError, match="restarts go with missing='em'"):
        bprog.learn(program, latent_rows(10, seed=3), restarts=3)


def test_enumerator_agrees_with_the_engine_on_every_missing_pattern():
    """The oracle itself: log P(observed) from the joint equals the engine's score on complete rows."""
    truth = bprog.read_spec(NETWORK)
    columns = sampled(50, seed=1, missing=0.0)
    assert observed_loglik(truth, columns) == pytest.approx(bprog.score(truth, columns).loglik, rel=1e-12)
    one = {n: np.array(["" if n == "C" else columns[n][0]], dtype=object) for n in NAMES}
    total = sum(np.exp(observed_loglik(truth, {**one, "C": np.array([c], dtype=object)})) for c in ("c0", "c1"))
    assert np.log(total) == pytest.approx(observed_loglik(truth, one), rel=1e-12)


@pytest.mark.parametrize("pattern", list(itertools.product([False, True], repeat=2)))
def test_each_pattern_of_two_columns_gives_the_enumerators_loglik(pattern):
    columns = sampled(200, seed=9, missing=0.0)
    for name, blank in zip("AC", pattern):
        if blank:
            columns[name][::3] = ""
    result = em(learnable("laplace"), columns, settings=EMSettings(iterations=3, tol=0))
    climbs(result)
    assert result.summary.loglik == pytest.approx(observed_loglik(result.program, columns), rel=1e-10)


def test_asking_each_term_once_gives_the_pattern_by_pattern_e_step(monkeypatch):
    """Many missing patterns: each term's family is asked once with soft evidence; same numbers."""
    estep = importlib.import_module("bprog.learn.estep")  # bprog.learn is also the function

    columns = sampled(300, seed=4, missing=0.3)
    by_pattern = em(learnable("laplace"), columns, settings=EMSettings(iterations=4, tol=0))
    monkeypatch.setattr(estep, "PATTERN_ROWS", 10**9)
    by_term = em(learnable("laplace"), columns, settings=EMSettings(iterations=4, tol=0))
    climbs(by_term)
    assert by_term.summary.loglik == pytest.approx(by_pattern.summary.loglik, rel=1e-12)
    for a, b in zip(by_pattern.program.terms, by_term.program.terms):
        np.testing.assert_allclose(b.probs, a.probs, rtol=0, atol=1e-12)
    assert by_term.summary.loglik == pytest.approx(observed_loglik(by_term.program, columns), rel=1e-10)


def test_a_variable_no_learned_term_reads_is_summed_out():
    """G has no column and is not latent: P(G | F A) stays fixed, and the log-likelihood sums G out."""
    columns = sampled(300, seed=6, missing=0.2)
    program = learnable("laplace")
    truth = bprog.read_spec(NETWORK)
    program = program.replace_terms({6: truth.terms[6]})  # P(G | F A) fixed, as written
    terms = [f.scope.text() for f in program.terms[:6]]
    given = {n: columns[n] for n in NAMES if n != "G"}
    result = em(program, given, terms, EMSettings(iterations=5, tol=0))
    climbs(result)
    assert result.program.terms[6] is truth.terms[6]
    blank_g = {**given, "G": np.array([""] * 300, dtype=object)}
    assert result.summary.loglik == pytest.approx(observed_loglik(result.program, blank_g), rel=1e-10)
