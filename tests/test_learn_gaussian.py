"""Learned gaussians equal means and covariances computed independently with numpy, by hand where small."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.errors import DataError
from bprog.learn import parameter_count
from bprog.writing import dump_spec

SPEC = """
variables:
  B: [u, v]
  X: {range: [0, 20]}
  Y: {range: [-10, 10]}
  D: {range: [-5, 6], circular: true}
decomposition: [P(B), P(X Y | B), P(D | B)]
forms:
  P(B): uniform
  P(X Y | B): {learn: {form: gaussian, min_sd: 0.01, unseen: UNSEEN}}
  P(D | B): {learn: {form: gaussian, min_sd: 0.01, unseen: UNSEEN}}
"""
VARIABLES = SPEC.split("decomposition:")[0]


def program(unseen: str = "uniform", spec: str = SPEC) -> bprog.Program:
    return bprog.read_spec(spec.replace("UNSEEN", unseen))


def small(terms: dict[str, str]) -> bprog.Program:
    """A program over the variables above with these forms (other variables uniform)."""
    forms = dict(terms)
    on_left = {name for term in forms for name in term[2:].split("|")[0].strip(" )").split()}
    forms.update({f"P({name})": "uniform" for name in ("B", "X", "Y", "D") if name not in on_left})
    lines = [VARIABLES + "decomposition: [" + ", ".join(forms) + "]", "forms:"]
    lines += [f"  {term}: {form}" for term, form in forms.items()]
    return bprog.read_spec("\n".join(lines))


def random_columns(seed: int, n: int = 300) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    b = rng.choice(["u", "v"], n)
    x = rng.integers(0, 21, n)
    y = np.clip(x - 10 + rng.integers(-3, 4, n), -10, 10)  # correlated with X
    d = (rng.integers(-2, 3, n) + 6 + 5) % 12 - 5  # around 6, wrapping to -5, -4
    return {"B": b, "X": x, "Y": y, "D": d}


def test_multivariate_mean_and_covariance_equal_numpy():
    data = random_columns(1)
    term = bprog.learn(program(), data).terms[1]
    for i, b in enumerate(["u", "v"]):
        rows = data["B"] == b
        xy = np.stack([data["X"][rows], data["Y"][rows]]).astype(float)
        np.testing.assert_allclose(term.mean[i], xy.mean(axis=1), rtol=1e-12)
        np.testing.assert_allclose(term.cov[i], np.cov(xy, bias=True), rtol=1e-10)  # maximum likelihood: / n


def test_one_dimensional_mean_and_sd_by_hand():
    prog = small({"P(X | B)": "{learn: {form: gaussian, min_sd: 0.01}}"})
    data = {"B": ["u", "u", "u", "v", "v"], "X": [1, 2, 6, 4, 4], "Y": [0] * 5, "D": [0] * 5}
    term = bprog.learn(prog, data).terms[0]
    # u: 1, 2, 6 -> mean 3, deviations -2, -1, 3 -> variance (4 + 1 + 9) / 3
    assert term.mean[0, 0] == pytest.approx(3.0)
    assert term.cov[0, 0, 0] == pytest.approx(14 / 3)
    # v: 4, 4 -> variance 0, floored at min_sd 0.01
    assert term.mean[1, 0] == 4.0
    assert term.cov[1, 0, 0] == pytest.approx(0.01**2)


def test_circular_mean_and_wrapped_deviation_by_hand():
    # D has period 12: 5, 6 and -5 (= 7) are centred on 6; -5, -4 and 6 (= -6) on -5.
    data = {"B": ["u"] * 3 + ["v"] * 3, "X": [0] * 6, "Y": [0] * 6, "D": [5, 6, -5, -5, -4, 6]}
    term = bprog.learn(program(), data).terms[2]
    assert term.mean[0, 0] == pytest.approx(6.0)
    assert term.mean[1, 0] == pytest.approx(-5.0)
    # wrapped deviations -1, 0, +1 in both cells
    np.testing.assert_allclose(term.cov[:, 0, 0], [2 / 3, 2 / 3])


def test_circular_and_linear_covariance_equal_numpy_on_wrapped_deviations():
    prog = small({"P(D X | B)": "{learn: {form: gaussian, min_sd: 0.01}}"})
    data = random_columns(2)
    term = bprog.learn(prog, data).terms[0]
    for i, b in enumerate(["u", "v"]):
        rows = data["B"] == b
        d, x = data["D"][rows].astype(float), data["X"][rows].astype(float)
        angle = 2 * np.pi * (d + 5) / 12
        mean_d = np.angle(np.exp(1j * angle).sum()) * 12 / (2 * np.pi) - 5
        dev = (d - mean_d + 6) % 12 - 6  # wrapped into [-6, 6)
        np.testing.assert_allclose((term.mean[i, 0] - mean_d) % 12, 0, atol=1e-9)
        assert -5.5 <= term.mean[i, 0] < 6.5  # written inside the domain's span
        np.testing.assert_allclose(term.mean[i, 1], x.mean())
        # deviations are taken from the means (the circular one for D), not re-centred: E[dev dev']
        deviations = np.stack([dev, x - x.mean()])
        expected = deviations @ deviations.T / rows.sum()
        np.testing.assert_allclose(term.cov[i], expected, rtol=1e-10, atol=1e-12)


def test_floor_on_a_perfectly_correlated_cell_by_hand():
    spec = SPEC.replace("min_sd: 0.01, unseen: UNSEEN}}\n  P(D", "min_sd: 0.5}}\n  P(D").replace("UNSEEN", "uniform")
    data = {"B": ["u", "u", "v"], "X": [0, 2, 5], "Y": [0, 2, 5], "D": [0, 0, 0]}
    term = bprog.learn(bprog.read_spec(spec), data).terms[1]
    # u: (0,0), (2,2) -> cov [[1, 1], [1, 1]], singular. In units of min_sd 0.5 it is [[4, 4], [4, 4]],
    # eigenvalue 8 along (1,1)/sqrt2 and 0 along (1,-1)/sqrt2, raised to 1: 8 uu' + 1 ww' = [[4.5, 3.5], [3.5, 4.5]],
    # times 0.5 * 0.5:
    np.testing.assert_allclose(term.cov[0], [[1.125, 0.875], [0.875, 1.125]], rtol=1e-12)
    # v: one sample -> zero covariance -> min_sd^2 on the diagonal
    np.testing.assert_allclose(term.cov[1], [[0.25, 0], [0, 0.25]], atol=1e-15)


def test_floor_per_variable_leaves_a_sufficient_spread_alone():
    spec = SPEC.replace("min_sd: 0.01, unseen: UNSEEN}}\n  P(D", "min_sd: {X: 1, Y: 0.1}}}\n  P(D")
    data = {"B": ["u"] * 4, "X": [3, 3, 3, 3], "Y": [0, 2, 0, 2], "D": [0] * 4}
    term = bprog.learn(program(spec=spec), data).terms[1]
    # X constant -> sd floored at 1; Y sd 1 > 0.1 kept; no correlation
    np.testing.assert_allclose(term.cov[0], [[1.0, 0.0], [0.0, 1.0]], atol=1e-12)


def test_default_floor_is_half_the_grid_step():
    spec = SPEC.replace("min_sd: 0.01, ", "")
    data = {"B": ["u", "v"], "X": [3, 3], "Y": [1, 1], "D": [2, 2]}
    term = bprog.learn(program(spec=spec), data).terms[2]
    np.testing.assert_allclose(term.cov[:, 0, 0], [0.25, 0.25])  # (0.5 * step 1) ** 2


def test_unseen_policies():
    data = {"B": ["u", "u", "u"], "X": [1, 2, 3], "Y": [0, 1, 5], "D": [0, 1, 2]}
    uniform = bprog.learn(program("uniform"), data).terms[1]
    assert uniform.mean[1].tolist() == [10.0, 0.0]  # the centres of X 0..20 and Y -10..10
    np.testing.assert_allclose(np.sqrt(np.diag(uniform.cov[1])), [1000 * 21, 1000 * 21])
    answer = bprog.learn(program("uniform"), data).ask("P(X | B=v)").probs
    np.testing.assert_allclose(answer, np.full(21, 1 / 21), rtol=1e-6)
    pooled = bprog.learn(program("pooled"), data).terms[1]
    np.testing.assert_allclose(pooled.mean[1], pooled.mean[0])
    np.testing.assert_allclose(pooled.cov[1], pooled.cov[0])
    with pytest.raises(DataError, match=r"learning P\(X Y \| B\) from <data>: no samples for B=v \(1 of 2 cells\)"):
        bprog.learn(program("error"), data)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 120), st.integers(0, 120))
def test_chunked_learning_equals_one_shot(seed, n, cut):
    data = random_columns(seed, n)
    prog = program()
    one_shot = bprog.learn(prog, data)
    session = bprog.learning(prog)
    for part in (slice(0, cut), slice(cut, None)):
        session = session.update({k: v[part] for k, v in data.items()})
    chunked = session.finalize()
    for a, b in zip(one_shot.terms[1:], chunked.terms[1:]):
        np.testing.assert_array_equal(a.mean, b.mean)  # integer data: the sums are exact
        np.testing.assert_array_equal(a.cov, b.cov)


def test_gaussian_of_labels_is_a_located_error():
    spec = SPEC.replace("P(B): uniform", "P(B): {learn: {form: gaussian}}").replace("UNSEEN", "uniform")
    with pytest.raises(bprog.SpecError, match=r"<string>:9: learn P\(B\): a gaussian needs numeric Left variables"):
        bprog.read_spec(spec)


# -- tied covariance and trimming ----------------------------------------------

def learned_term(form: str, data: dict, term: str = "P(X | B)") -> bprog.forms.Form:
    return bprog.learn(small({term: form}), data).terms[0]


def test_tied_covariance_is_the_pooled_within_cell_covariance_by_hand():
    data = {"B": ["u", "u", "u", "v", "v"], "X": [1, 2, 6, 4, 8], "Y": [0] * 5, "D": [0] * 5}
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, covariance: tied}}", data)
    # u: mean 3, squared deviations 4 + 1 + 9; v: mean 6, squared deviations 4 + 4 -> (14 + 8) / 5 for both cells
    np.testing.assert_allclose(term.mean[:, 0], [3.0, 6.0])
    np.testing.assert_allclose(term.cov[:, 0, 0], [22 / 5, 22 / 5])


def test_tied_covariance_equals_numpy_on_two_dimensions_and_floors_once():
    data = random_columns(3)
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, covariance: tied}}", data, "P(X Y | B)")
    scatter = np.zeros((2, 2))
    for b in ("u", "v"):
        rows = data["B"] == b
        xy = np.stack([data["X"][rows], data["Y"][rows]]).astype(float)
        scatter += np.cov(xy, bias=True) * rows.sum()
    np.testing.assert_allclose(term.cov[0], scatter / len(data["B"]), rtol=1e-10)
    np.testing.assert_array_equal(term.cov[0], term.cov[1])
    # a floor above the pooled spread raises it, the same for every cell
    floored = learned_term("{learn: {form: gaussian, min_sd: 100, covariance: tied}}", data, "P(X Y | B)")
    np.testing.assert_allclose(floored.cov[0], np.eye(2) * 100**2, rtol=1e-9)
    np.testing.assert_array_equal(floored.cov[0], floored.cov[1])


def test_tied_covariance_with_pooled_unseen_cells_and_its_parameter_count():
    data = {"B": ["u", "u", "u"], "X": [1, 2, 6], "Y": [0] * 3, "D": [0] * 3}
    prog = small({"P(X | B)": "{learn: {form: gaussian, min_sd: 0.01, covariance: tied, unseen: pooled}}"})
    learned = bprog.learn(prog, data)
    term = learned.terms[0]
    np.testing.assert_allclose(term.mean[:, 0], [3.0, 3.0])
    np.testing.assert_allclose(term.cov[:, 0, 0], [14 / 3, 14 / 3])
    # the unseen cell's mean is the seen one's: one mean and one variance in all, counted once each
    assert parameter_count(learned)[0] == 2
    # BIC counts a mean per cell and one variance when tied; a mean and a variance per cell when not
    both = {"B": ["u", "u", "u", "v", "v"], "X": [1, 2, 6, 4, 8], "Y": [0] * 5, "D": [0] * 5}
    assert parameter_count(bprog.learn(prog, both))[0] == 2 + 1
    full = small({"P(X | B)": "{learn: {form: gaussian, min_sd: 0.01}}"})
    assert parameter_count(bprog.learn(full, both))[0] == 2 * 2
    # a saved tied term writes its variance once, and counts the same after reloading
    text = dump_spec(bprog.learn(prog, both))
    assert "sd: 2.0976" in text
    assert parameter_count(bprog.read_spec(text))[0] == 3


def test_trim_drops_samples_far_from_the_cell_median_by_hand():
    data = {"B": ["u"] * 5 + ["v"] * 3, "X": [0, 0, 1, 1, 9, 5, 6, 20], "Y": [0] * 8, "D": [0] * 8}
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, trim: 3}}", data)
    # u: total distance to the samples 0, 0, 1, 1, 9 is 11 from 0 and 10 from 1, so the median is 1;
    # 9 is 8 away -> dropped; 0, 0, 1, 1: mean 0.5, variance 0.25
    np.testing.assert_allclose(term.mean[:, 0], [0.5, 5.5])
    # v: median 6, 20 is 14 away -> dropped; 5, 6: mean 5.5, variance 0.25
    np.testing.assert_allclose(term.cov[:, 0, 0], [0.25, 0.25])
    assert term.provenance.trimmed == 2
    assert "trimmed 2 of 8 samples" in term.comment


def test_trim_measures_circular_distances_around_the_circle():
    # D is circular with period 12: 6, -5, -4 are neighbours of 5; a linear trim would drop them
    data = {"B": ["u"] * 5, "X": [0] * 5, "Y": [0] * 5, "D": [5, 5, 6, -5, 0]}
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, trim: 2}}", data, "P(D | B)")
    # median 5 (total wrapped distance 0+0+1+2+5 = 8); 0 is 5 away -> dropped; 5, 5, 6, 7 (= -5): circular mean ~5.71
    assert term.provenance.trimmed == 1
    angles = 2 * np.pi * np.array([5, 5, 6, 7]) / 12
    expected = np.angle(np.exp(1j * angles).sum()) * 12 / (2 * np.pi)
    assert term.mean[0, 0] == pytest.approx(expected)


def test_trim_of_one_variable_keeps_the_joint_estimate_of_the_others():
    data = random_columns(4)
    data["X"][:5] = 20  # far from the u/v medians of X in most draws
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, trim: {X: 6}}}", data, "P(X Y | B)")
    for i, b in enumerate(["u", "v"]):
        rows = data["B"] == b
        x, y = data["X"][rows].astype(float), data["Y"][rows].astype(float)
        centre = min(np.unique(x), key=lambda c: (np.abs(x - c).sum(), c))
        keep = np.abs(x - centre) <= 6
        xy = np.stack([x[keep], y[keep]])
        np.testing.assert_allclose(term.mean[i], xy.mean(axis=1), rtol=1e-12)
        np.testing.assert_allclose(term.cov[i], np.cov(xy, bias=True), rtol=1e-9)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 120), st.integers(0, 120))
def test_trimmed_tied_learning_in_chunks_equals_one_shot(seed, n, cut):
    data = random_columns(seed, n)
    prog = small({"P(X Y | B)": "{learn: {form: gaussian, trim: {X: 4}, covariance: tied, unseen: pooled}}",
                  "P(D | B)": "{learn: {form: gaussian, trim: 2}}"})
    one_shot = bprog.learn(prog, data)
    session = bprog.learning(prog)
    for part in (slice(0, cut), slice(cut, None)):
        session = session.update({k: v[part] for k, v in data.items()})
    chunked = session.finalize()
    for a, b in zip(one_shot.terms[:2], chunked.terms[:2]):
        np.testing.assert_array_equal(a.mean, b.mean)
        np.testing.assert_array_equal(a.cov, b.cov)


def test_tied_and_trim_settings_save_and_reload():
    form = "{learn: {form: gaussian, min_sd: 0.5, covariance: tied, trim: {X: 3}, unseen: pooled}}"
    prog = small({"P(X Y | B)": form})
    assert prog.terms[0].config.covariance == "tied" and dict(prog.terms[0].config.trim) == {"X": 3.0}
    text = dump_spec(prog)
    assert "covariance: tied" in text and "trim: {X: 3" in text.replace("3.0", "3")
    again = bprog.read_spec(text)
    assert again.terms[0].config == prog.terms[0].config
    learned = bprog.learn(prog, random_columns(5))
    assert "(gaussian, min_sd X 0.5, Y 0.5, covariance tied, trim X 3, unseen pooled)" in dump_spec(learned)


@pytest.mark.parametrize("form, message", [
    ("{learn: {form: gaussian, covariance: diagonal}}", r"<string>:\d+: learn P\(X\): covariance must be one of "
                                                        r"full, tied, got 'diagonal'"),
    ("{learn: {form: gaussian, trim: 0}}", r"learn P\(X\): trim must be a positive number, got 0"),
    ("{learn: {form: gaussian, trim: {Y: 1}}}", r"learn P\(X\): trim: 'Y' is not a Left variable; valid: X"),
    ("{learn: {form: gaussian, trim: [1]}}", r"learn P\(X\): trim is a number, or a mapping of Left variables"),
    ("{learn: {form: table, trim: 1}}", r"unknown key 'trim' \(trim is for gaussian forms\)"),
])
def test_tied_and_trim_errors_are_located(form, message):
    with pytest.raises(bprog.SpecError, match=message):
        small({"P(X)": form})


def test_unseen_pooled_over_a_right_variable_by_hand():
    spec = """
variables: {A: [a1, a2], B: [u, v], X: {range: [0, 20]}}
decomposition: [P(A), P(B), P(X | A B)]
forms:
  P(A): uniform
  P(B): uniform
  P(X | A B): {learn: {form: gaussian, min_sd: 0.01, unseen: UNSEEN, covariance: COV}}
"""
    data = {"A": ["a1", "a1", "a2"], "B": ["u", "u", "u"], "X": [1, 3, 10]}
    full = bprog.learn(bprog.read_spec(spec.replace("UNSEEN", "{pooled: [B]}").replace("COV", "full")), data)
    term = full.terms[2]
    # (a1, v) gets the samples of A=a1: 1, 3 -> mean 2, variance 1; (a2, v) those of A=a2: one 10 -> floored
    assert term.mean[0, 1, 0] == pytest.approx(2.0) and term.cov[0, 1, 0, 0] == pytest.approx(1.0)
    assert term.mean[1, 1, 0] == pytest.approx(10.0) and term.cov[1, 1, 0, 0] == pytest.approx(0.01**2)
    tied = bprog.learn(bprog.read_spec(spec.replace("UNSEEN", "{pooled: [B]}").replace("COV", "tied")), data)
    # tied: within-cell variance (1 + 1 + 0) / 3 for every cell; the unseen means as above
    np.testing.assert_allclose(tied.terms[2].cov[..., 0, 0], np.full((2, 2), 2 / 3))
    np.testing.assert_allclose(tied.terms[2].mean[..., 0], [[2.0, 2.0], [10.0, 10.0]])
    # pooled over A instead: (a1, v) and (a2, v) have no B=v samples anywhere -> all samples: mean 14/3
    over_a = bprog.learn(bprog.read_spec(spec.replace("UNSEEN", "{pooled: [A]}").replace("COV", "full")), data)
    np.testing.assert_allclose(over_a.terms[2].mean[:, 1, 0], [14 / 3, 14 / 3])
    text = dump_spec(bprog.read_spec(spec.replace("UNSEEN", "{pooled: [B]}").replace("COV", "full")))
    assert "unseen: {pooled: [B]}" in text
    assert bprog.read_spec(text).terms[2].config.pool == ("B",)


def test_two_trimmed_variables_are_trimmed_in_turn_and_keep_a_sample():
    # X alone: 0, 4, 2, 4 -> total distances 10 from 0, 6 from 2, 6 from 4: median 2 (first of the tie); only
    # (2, 1) is within 1. Y's median is then taken over what is kept: 1. Medians taken separately (2 and 3)
    # would have kept nothing.
    data = {"B": ["u"] * 4, "X": [0, 4, 2, 4], "Y": [3, 3, 1, 3], "D": [0] * 4}
    term = learned_term("{learn: {form: gaussian, min_sd: 0.01, trim: {X: 1, Y: 1}, covariance: tied}}", data,
                        "P(X Y | B)")
    assert term.provenance.trimmed == 3
    np.testing.assert_allclose(term.mean[0], [2.0, 1.0])
    np.testing.assert_allclose(term.cov[0], np.eye(2) * 0.01**2)  # one sample: the floor


def test_trim_ties_follow_the_domain_order_and_distances_are_compared_within_rounding():
    spec = """
variables: {B: [u, v], Z: {values: [0.4, 0.0, 0.1, 0.2, 0.3]}}
decomposition: [P(B), P(Z | B)]
forms:
  P(B): uniform
  P(Z | B): {learn: {form: gaussian, min_sd: 0.01, trim: TRIM}}
"""
    # u: 0.4 and 0.0 tie (total distance 0.4 each); 0.4 comes first in the domain, so with trim 0.1 only it stays
    # v: median 0.1, and 0.4 is 0.3 away -- 0.30000000000000004 in floating point, kept by a trim of 0.3
    data = {"B": ["u", "u", "v", "v", "v", "v"], "Z": [0.4, 0.0, 0.1, 0.1, 0.1, 0.4]}
    term = bprog.learn(bprog.read_spec(spec.replace("TRIM", "0.1")), data).terms[1]
    assert term.mean[0, 0] == pytest.approx(0.4)
    term = bprog.learn(bprog.read_spec(spec.replace("TRIM", "0.3")), data).terms[1]
    assert term.mean[1, 0] == pytest.approx(0.175)
    assert term.provenance.trimmed == 1  # only u's 0.0 (0.4 away from 0.4)


def test_trim_refuses_statistics_too_large_to_keep():
    spec = """
variables: {B: [u, v], X: {range: [0, 5000]}, Y: {range: [0, 5000]}}
decomposition: [P(B), P(X Y | B)]
forms:
  P(B): uniform
  P(X Y | B): {learn: {form: gaussian, trim: TRIM}}
"""
    # per cell (2) and per value of X and Y (5001 each): 50,020,002 statistics, as many as the term's table has
    # entries: since the tables are counted when the spec is read (issue 24), the table's limit refuses it first
    with pytest.raises(bprog.LimitError, match=r"<string>:3: decomposition\[1\]: the table of P\(X Y \| B\) would "
                                               r"hold 50,020,002 entries, more than the 16,777,216"):
        bprog.read_spec(spec.replace("TRIM", "3"))
    smaller = spec.replace("5000", "2000")  # 8,008,002 entries
    assert bprog.read_spec(smaller.replace("TRIM", "{X: 3}")).terms[1].config.trim == {"X": 3.0}  # 4,002: fine
