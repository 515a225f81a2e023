"""Structure from data: scores against closed forms, counts against a plain counter, searches against an
exhaustive one, the PC tests against scipy, the learned spec against tables computed from counts, and the
command's one-line errors."""

from __future__ import annotations

import functools
import itertools
import math
import warnings
from collections import Counter
from io import StringIO
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2, chi2_contingency

import bprog
from bprog.cli import main
from bprog.data import Data
from bprog.learn.structure import StructureConfig, learn_structure, network_score, structure_score
from bprog.learn.structure import coded as coded_module
from bprog.learn.structure.coded import code
from bprog.learn.structure.pc import Independence
from bprog.progress import Progress

ROOT = Path(__file__).resolve().parent.parent
SPRINKLER = bprog.load(ROOT / "specs/examples/sprinkler.yaml")
NAMES = ("Cloudy", "Rain", "Sprinkler", "Wet")
# Eight rows of A, B: A = a0 three times (B = b0, b0, b1), a1 five times (B = b0, b1, b1, b1, b1).
TINY = "A,B\na0,b0\na0,b0\na0,b1\na1,b0\na1,b1\na1,b1\na1,b1\na1,b1\n"


@functools.lru_cache(maxsize=None)
def sprinkler_rows(rows: int, seed: int) -> dict[str, np.ndarray]:
    return SPRINKLER.sample(rows, np.random.default_rng(seed))


def rows_of(data: dict[str, np.ndarray]) -> list[tuple]:
    return list(zip(*(data[n].tolist() for n in NAMES)))


def plain_bic(rows: list[tuple], parents: dict[str, tuple[str, ...]], cards: dict[str, int],
              known: dict | None = None) -> float:
    """BIC counted with a Counter and math.log: the log-likelihood of the ML tables less (r-1) q ln(N) / 2
    (``known``: the families counted so far, by child and parent set)."""
    known = {} if known is None else known
    total = 0.0
    for child, ps in parents.items():
        if (child, ps) not in known:
            c, idx = NAMES.index(child), [NAMES.index(p) for p in ps]
            joint = Counter((tuple(r[i] for i in idx), r[c]) for r in rows)
            cell = Counter(tuple(r[i] for i in idx) for r in rows)
            known[child, ps] = sum(n * math.log(n / cell[j]) for (j, _), n in joint.items()) \
                - (cards[child] - 1) * math.prod(cards[p] for p in ps) * math.log(len(rows)) / 2
        total += known[child, ps]
    return total


def is_acyclic(parents: dict[str, tuple[str, ...]]) -> bool:
    left = dict(parents)
    while left:
        roots = [v for v, ps in left.items() if not set(ps) & set(left)]
        if not roots:
            return False
        for v in roots:
            del left[v]
    return True


def neighbours(parents: dict[str, tuple[str, ...]]):
    """Every DAG one arc away: added, removed or reversed."""
    for a, b in itertools.permutations(NAMES, 2):
        changed = {v: set(ps) for v, ps in parents.items()}
        if a in changed[b]:
            changed[b].discard(a)
            yield {v: tuple(sorted(ps)) for v, ps in changed.items()}
            changed[a].add(b)
        elif b not in changed[a]:
            changed[b].add(a)
        else:
            continue
        candidate = {v: tuple(sorted(ps)) for v, ps in changed.items()}
        if is_acyclic(candidate):
            yield candidate


def skeleton_and_v_structures(parents) -> tuple[set, set]:
    edges = {frozenset((p, c)) for c, ps in parents.items() for p in ps}
    colliders = {(frozenset((x, y)), z) for z, ps in parents.items() for x, y in itertools.combinations(ps, 2)
                 if frozenset((x, y)) not in edges}
    return edges, colliders


# -- scores ----------------------------------------------------------------
def test_the_scores_of_two_variables_equal_their_closed_forms(tmp_path):
    path = tmp_path / "tiny.csv"
    path.write_text(TINY)
    coded = code(bprog.read_csv(path))
    a, b = coded.position("A"), coded.position("B")
    arc = network_score(coded, [((a,), ()), ((b,), (a,))], ess=1.0)
    loglik = 3 * math.log(3 / 8) + 5 * math.log(5 / 8) + 2 * math.log(2 / 3) + math.log(1 / 3) + math.log(1 / 5) \
        + 4 * math.log(4 / 5)
    g = math.lgamma
    bdeu = (g(1) - g(9) + g(0.5 + 3) - g(0.5) + g(0.5 + 5) - g(0.5)
            + g(0.5) - g(0.5 + 3) + g(0.25 + 2) - g(0.25) + g(0.25 + 1) - g(0.25)
            + g(0.5) - g(0.5 + 5) + g(0.25 + 1) - g(0.25) + g(0.25 + 4) - g(0.25))
    assert arc.params == 1 + 2
    assert arc.loglik == pytest.approx(loglik, rel=1e-12)
    assert arc.bic == pytest.approx(loglik - 3 * math.log(8) / 2, rel=1e-12)
    assert arc.aic == pytest.approx(loglik - 3, rel=1e-12)
    assert arc.bdeu == pytest.approx(bdeu, rel=1e-12)
    reversed_ = network_score(coded, [((b,), ()), ((a,), (b,))], ess=1.0)  # B -> A: the same class, same scores
    assert (reversed_.loglik, reversed_.bdeu) == pytest.approx((arc.loglik, arc.bdeu), rel=1e-12)
    apart = network_score(coded, [((a,), ()), ((b,), ())], ess=2.0)
    assert apart.loglik == pytest.approx(3 * math.log(3 / 8) + 5 * math.log(5 / 8) + 3 * math.log(3 / 8)
                                         + 5 * math.log(5 / 8), rel=1e-12)
    assert apart.bdeu == pytest.approx(2 * (g(2) - g(10) + g(1 + 3) - g(1) + g(1 + 5) - g(1)), rel=1e-12)


def test_compare_ranks_hand_written_structures_by_the_same_scores(tmp_path, capsys):
    (tmp_path / "tiny.csv").write_text(TINY)
    (tmp_path / "arc.yaml").write_text("variables: {A: [a0, a1], B: [b0, b1]}\ndecomposition: [P(A), P(B | A)]\n"
                                       "forms: {P(A): uniform, P(B | A): uniform}\n")
    (tmp_path / "joint.yaml").write_text("variables: {A: [a0, a1], B: [b0, b1]}\ndecomposition: [P(A B)]\n"
                                         "forms: {P(A B): uniform}\n")
    assert main(["compare", str(tmp_path / "arc.yaml"), str(tmp_path / "joint.yaml"), "--data",
                 str(tmp_path / "tiny.csv"), "--score", "aic"]) == 0
    lines = capsys.readouterr().out.splitlines()
    loglik = 3 * math.log(3 / 8) + 5 * math.log(5 / 8) + 2 * math.log(2 / 3) + math.log(1 / 3) + math.log(1 / 5) \
        + 4 * math.log(4 / 5)
    arc, joint = lines[1].split(), lines[2].split()
    assert arc[1:4] == ["8", "3", f"{loglik:.3f}"] and arc[5] == f"{loglik - 3:.3f}"
    # P(A B) is one family of four values: the same maximum-likelihood fit, as many parameters
    assert joint[1:4] == ["8", "3", f"{loglik:.3f}"]
    assert lines[3].startswith("best by aic: ")


def test_the_bic_is_pyagrums_times_ln_2(tmp_path):
    with warnings.catch_warnings():  # pyAgrum's SWIG layer warns on import
        warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
        gum = pytest.importorskip("pyagrum", reason="needs the optional extra: pip install 'bprog[interop]'")
    data = sprinkler_rows(500, 3)
    path = tmp_path / "rows.csv"
    path.write_text(",".join(NAMES) + "\n" + "".join(",".join(r) + "\n" for r in rows_of(data)))
    learner = gum.BNLearner(str(path))
    learner.useScoreBIC()
    learner.useNoPrior()
    coded = code(bprog.read_csv(path))
    for child, parents in [("Wet", ("Rain", "Sprinkler")), ("Rain", ()), ("Cloudy", ("Wet",))]:
        ours = network_score(coded, [((coded.position(child),), [coded.position(p) for p in parents])]).bic
        assert ours == pytest.approx(learner.score(child, list(parents)) * math.log(2), rel=1e-10)


def test_the_bic_is_pgmpys(tmp_path):
    pytest.importorskip("pgmpy", reason="needs the optional extra: pip install 'bprog[interop]'")
    pandas = pytest.importorskip("pandas")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # pgmpy.estimators warns of its own renamings
        from pgmpy.estimators import BIC
    data = sprinkler_rows(500, 3)
    coded = code(Data(data))
    theirs = BIC(pandas.DataFrame({n: data[n].astype(str) for n in NAMES}))
    for child, parents in [("Wet", ("Rain", "Sprinkler")), ("Rain", ()), ("Cloudy", ("Wet",))]:
        ours = network_score(coded, [((coded.position(child),), [coded.position(p) for p in parents])]).bic
        assert ours == pytest.approx(theirs.local_score(child, list(parents)), rel=1e-10)


# -- counts ----------------------------------------------------------------
@pytest.mark.parametrize("compact_at, int32_bound", [(coded_module.COMPACT_AT, coded_module.INT32_BOUND), (4, 8)])
def test_family_counts_equal_a_plain_count(compact_at, int32_bound, monkeypatch):
    monkeypatch.setattr(coded_module, "COMPACT_AT", compact_at)  # 4: every key is renumbered on the way
    monkeypatch.setattr(coded_module, "INT32_BOUND", int32_bound)  # 8: and widened to int64
    rng = np.random.default_rng(0)
    columns = {"X": rng.integers(0, 3, 300), "Y": rng.integers(0, 5, 300), "Z": rng.integers(0, 2, 300),
               "W": rng.integers(0, 200, 300)}
    coded = code(Data(columns))
    plain = list(zip(*(coded.codes[i].tolist() for i in range(4))))
    for child, parents in [(0, ()), (0, (1,)), (1, (0, 2)), (2, (3, 1)), (0, (3, 1, 2))]:
        family = coded.family((child,), parents)
        expected = Counter((tuple(r[p] for p in parents), r[child]) for r in plain)
        assert family.configurations == math.prod(coded.cards[p] for p in parents)
        assert sorted(family.counts[family.counts > 0].tolist()) == sorted(expected.values())
        assert family.counts.sum(axis=1).max() == max(Counter(tuple(r[p] for p in parents) for r in plain).values())
    assert coded.family((0,), (3, 1, 2)).observed_only  # 200 x 5 x 2 x 3 cells over 300 rows: only those seen
    assert coded.variables[1].values == (0, 1, 2, 3, 4)


@pytest.mark.parametrize("score", ["bic", "aic", "loglik", "bdeu"])
def test_candidates_counted_together_score_as_each_counted_alone(score):
    from bprog.learn.structure.scores import FamilyScores, Scoring

    rng = np.random.default_rng(1)
    coded = code(Data({f"V{i}": rng.integers(0, 2 + i % 3, 400) for i in range(6)}))
    together, alone = FamilyScores(coded, Scoring(score)), FamilyScores(coded, Scoring(score))
    for child, parents in [(0, frozenset()), (1, frozenset({0, 2})), (5, frozenset({3}))]:
        extra = [u for u in range(6) if u != child and u not in parents]
        expected = [alone(child, parents | {u}) for u in extra]
        assert together.with_each(child, parents, extra) == pytest.approx(expected, rel=1e-12, abs=1e-9)


# -- searches --------------------------------------------------------------
@pytest.mark.parametrize("method", ["hill", "tabu"])
def test_the_search_finds_the_best_of_every_dag_and_no_move_improves_it(method):
    data = sprinkler_rows(1000, 1)
    rows, cards = rows_of(data), {n: SPRINKLER.variables[n].card for n in NAMES}
    found = learn_structure(data, StructureConfig(method=method, seed=2))
    parents = {n: tuple(sorted(found.parents[n])) for n in NAMES}
    assert found.score.bic == pytest.approx(plain_bic(rows, parents, cards), rel=1e-12)
    assert all(plain_bic(rows, other, cards) <= found.score.bic + 1e-9 for other in neighbours(parents))
    every = [dict(zip(NAMES, choice)) for choice in itertools.product(
        *(list(itertools.chain.from_iterable(itertools.combinations([m for m in NAMES if m != n], k)
                                             for k in range(4))) for n in NAMES))]
    dags = [d for d in every if is_acyclic(d)]
    assert len(dags) == 543  # the DAGs on four labelled nodes
    known: dict = {}
    assert found.score.bic == pytest.approx(max(plain_bic(rows, d, cards, known) for d in dags), rel=1e-12)


@pytest.mark.parametrize("method", ["hill", "tabu", "pc"])
def test_each_method_finds_the_sprinklers_equivalence_class(method):
    found = learn_structure(sprinkler_rows(5000, 0), StructureConfig(method=method))
    truth = {t.scope.left[0].name: tuple(v.name for v in t.scope.right) for t in SPRINKLER.terms}
    assert skeleton_and_v_structures(found.parents) == skeleton_and_v_structures(truth)
    assert skeleton_and_v_structures(truth)[1] == {(frozenset(("Rain", "Sprinkler")), "Wet")}


def test_required_forbidden_and_bounded_arcs_are_kept():
    data = sprinkler_rows(2000, 0)
    found = learn_structure(data, StructureConfig(require=(("Wet", "Cloudy"),), forbid=(("Rain", "Wet"),
                                                                                       ("Wet", "Rain")),
                                                  max_parents=1))
    assert ("Wet", "Cloudy") in found.arcs
    assert not {("Rain", "Wet"), ("Wet", "Rain")} & set(found.arcs)
    assert max(len(ps) for ps in found.parents.values()) <= 1
    assert learn_structure(data, StructureConfig(max_parents=0)).arcs == ()
    pc = learn_structure(data, StructureConfig(method="pc", forbid=(("Rain", "Wet"), ("Wet", "Rain")),
                                               require=(("Wet", "Cloudy"),)))
    assert ("Wet", "Cloudy") in pc.arcs and not {("Rain", "Wet"), ("Wet", "Rain")} & set(pc.arcs)


@pytest.mark.parametrize("test", ["g", "chi2"])
def test_the_independence_tests_equal_scipys_contingency_tests(test):
    data = sprinkler_rows(400, 4)
    coded = code(Data(data))
    x, y, z = (coded.position(n) for n in ("Rain", "Sprinkler", "Cloudy"))
    table = coded.table_counts(y, [x])
    expected = chi2_contingency(table, correction=False, lambda_="log-likelihood" if test == "g" else None).pvalue
    assert Independence(coded, test).p_value(x, y, ()) == pytest.approx(expected, rel=1e-10)
    # given Cloudy: the statistics and degrees of freedom add over its two strata
    mask = coded.codes[z] == 0
    parts = [chi2_contingency(np.histogram2d(coded.codes[x][m], coded.codes[y][m], bins=(2, 2),
                                             range=((0, 2), (0, 2)))[0], correction=False,
                              lambda_="log-likelihood" if test == "g" else None) for m in (mask, ~mask)]
    pooled = chi2.sf(sum(p.statistic for p in parts), sum(p.dof for p in parts))
    assert Independence(coded, test).p_value(x, y, (z,)) == pytest.approx(pooled, rel=1e-10)


# -- the command -----------------------------------------------------------
def write_rows(path: Path, data: dict[str, np.ndarray]) -> Path:
    path.write_text(",".join(NAMES) + "\n" + "".join(",".join(r) + "\n" for r in rows_of(data)))
    return path


@pytest.mark.parametrize("method, how", [("tabu", "tabu, bic"), ("pc", "pc, g tests at alpha 0.05")])
def test_the_learned_spec_answers_as_the_tables_its_counts_give(method, how, tmp_path, capsys):
    data = sprinkler_rows(2000, 5)
    csv = write_rows(tmp_path / "rows.csv", data)
    out = tmp_path / "learned.yaml"
    assert main(["structure", str(csv), "--out", str(out), "--method", method, "--quiet"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith(f"learned 4 arcs ({how}) from 2000 rows; bic -") and printed[1] == f"wrote {out}"
    learned = bprog.load(out)
    parents = {t.scope.left[0].name: tuple(v.name for v in t.scope.right) for t in learned.terms}
    values = {n: learned.variables[n].values for n in NAMES}
    rows = rows_of(data)

    def laplace(child: str, config: dict[str, str]) -> float:  # (n + 1) / (n_cell + r), from the rows
        cell = [r for r in rows if all(r[NAMES.index(p)] == config[p] for p in parents[child])]
        hits = sum(1 for r in cell if r[NAMES.index(child)] == config[child])
        return (hits + 1) / (len(cell) + len(values[child]))

    joint = {combo: math.prod(laplace(n, dict(zip(NAMES, combo))) for n in NAMES)
             for combo in itertools.product(*(values[n] for n in NAMES))}
    wet = {c: p for c, p in joint.items() if c[3] == "wet"}
    rain = [sum(p for c, p in wet.items() if c[1] == v) / sum(wet.values()) for v in values["Rain"]]
    np.testing.assert_allclose(learned.ask("P(Rain | Wet=wet)").probs, rain, rtol=1e-12)


def test_variables_from_a_spec_give_the_domains_and_bdeu_the_prior(tmp_path, capsys):
    csv = tmp_path / "rows.csv"
    csv.write_text(TINY)
    (tmp_path / "vars.yaml").write_text("variables: {A: [a0, a1, a2], B: [b0, b1]}\ndecomposition: [P(A B)]\n"
                                        "forms: {P(A B): uniform}\n")
    out = tmp_path / "learned.yaml"
    assert main(["structure", str(csv), "--out", str(out), "--variables", str(tmp_path / "vars.yaml"),
                 "--score", "bdeu", "--max-parents", "0"]) == 0
    capsys.readouterr()
    learned = bprog.load(out)
    assert learned.variables["A"].values == ("a0", "a1", "a2")
    # BDeu's pseudo-count for P(A): ess / (q r) = 1 / 3 on each of the three values, a2 never seen
    np.testing.assert_allclose(learned.ask("P(A)").probs, [(3 + 1 / 3) / 9, (5 + 1 / 3) / 9, (1 / 3) / 9])


def test_progress_is_shown_when_asked():
    stream = StringIO()
    with Progress("bprog structure", unit="moves", stream=stream, enabled=True) as bar:
        learn_structure(sprinkler_rows(500, 0), StructureConfig(restarts=0), progress=bar)
    lines = stream.getvalue().splitlines()
    assert lines and all(line.startswith("bprog structure: ") and " moves " in line for line in lines)
    assert "score -" in lines[-1]


@pytest.mark.parametrize("args, message", [
    (["--require", "Rain->Snow"], "--require 'Rain->Snow': 'Snow' is not a variable of "),
    (["--require", "Rain->Wet", "--require", "Wet->Cloudy", "--require", "Cloudy->Rain"],
     "--require: the required arcs make a cycle: "),
    (["--require", "Rain->Wet", "--forbid", "Rain->Wet"], "--require 'Rain->Wet' and --forbid 'Rain->Wet' name the "
                                                          "same arc"),
    (["--max-parents", "-1"], "--max-parents must be a whole number >= 0, got -1"),
    (["--forbid", "Rain"], "--forbid 'Rain': expected an arc PARENT->CHILD"),
    (["--alpha", "2", "--method", "pc"], "--alpha (the tests' significance level) must be between 0 and 1, got 2"),
])
def test_bad_options_are_one_line_and_exit_2_writing_nothing(args, message, tmp_path, capsys):
    csv = write_rows(tmp_path / "rows.csv", sprinkler_rows(200, 0))
    out = tmp_path / "learned.yaml"
    assert main(["structure", str(csv), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bprog: ") and message in err and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize("text, message", [
    ("", "the file is empty"),
    ("A,B\n", "the file has a header but no data rows"),
    ("A,B\na0,b0\na1,\n", "column B: empty cell"),
    ("A,B c\na0,b0\n", "column 'B c' is not a valid variable name"),
])
def test_bad_data_is_one_located_line(text, message, tmp_path, capsys):
    csv = tmp_path / "rows.csv"
    csv.write_text(text)
    out = tmp_path / "learned.yaml"
    assert main(["structure", str(csv), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bprog: {csv}") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_structure_score_names_a_missing_column():
    with pytest.raises(bprog.DataError, match="missing column 'Wet'"):
        structure_score(SPRINKLER, Data({n: sprinkler_rows(50, 0)[n] for n in NAMES[:3]}))


def test_the_committed_sprinkler_rows_are_what_the_script_makes(tmp_path):
    import importlib.util

    found = importlib.util.spec_from_file_location("make_sprinkler_data",
                                                   ROOT / "specs/examples/data/make_sprinkler_data.py")
    module = importlib.util.module_from_spec(found)
    found.loader.exec_module(module)
    module.main(tmp_path)
    assert (tmp_path / "sprinkler.csv").read_bytes() == (ROOT / "specs/examples/data/sprinkler.csv").read_bytes()


def test_a_search_over_too_many_variables_is_refused_before_it_starts():
    wide = Data({f"V{i}": np.zeros(3, dtype=int) for i in range(201)}, "wide.csv")
    with pytest.raises(bprog.LimitError, match="wide.csv: 201 variables, more than the 200"):
        learn_structure(wide)


def hamming(found: dict[str, tuple[str, ...]], truth: dict[str, tuple[str, ...]]) -> int:
    """Pairs of variables whose arc differs: missing, extra or reversed."""
    arcs = [{(p, c) for c, ps in g.items() for p in ps} for g in (found, truth)]
    pairs = {frozenset(a) for a in arcs[0] | arcs[1]}
    return sum(1 for pair in pairs if {a for a in arcs[0] if set(a) == pair} != {a for a in arcs[1] if set(a) == pair})


@pytest.mark.slow
def test_on_alarm_the_learned_dag_scores_at_least_pyagrums_and_is_no_farther_from_alarm(tmp_path):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
        gum = pytest.importorskip("pyagrum", reason="needs the optional extra: pip install 'bprog[interop]'")
    from bprog.api import load_any
    from bprog.interop import example_network

    network = load_any(example_network("alarm"))
    drawn = network.sample(5000, np.random.default_rng(1))
    names = list(network.variables)
    path = tmp_path / "alarm.csv"
    path.write_text(",".join(names) + "\n" + "".join(",".join(r) + "\n" for r in zip(*(drawn[n] for n in names))))
    learner = gum.BNLearner(str(path))
    learner.useGreedyHillClimbing()
    learner.useScoreBIC()
    learner.useNoPrior()
    dag = learner.learnDAG()
    theirs = {learner.nameFromId(c): tuple(learner.nameFromId(p) for p in dag.parents(c)) for c in dag.nodes()}
    coded = code(bprog.read_csv(path))
    their_bic = network_score(coded, [((coded.position(c),), [coded.position(p) for p in ps])
                                      for c, ps in theirs.items()]).bic
    ours = learn_structure(bprog.read_csv(path), StructureConfig(method="tabu"))
    truth = {t.scope.left[0].name: tuple(v.name for v in t.scope.right) for t in network.terms}
    assert ours.score.bic >= their_bic
    assert hamming(ours.parents, truth) <= hamming(theirs, truth) + 5


def test_pc_orients_a_collider_and_what_meeks_first_rule_implies():
    from bprog.learn.structure.pc import Skeleton, orient
    from bprog.learn.structure.search import Constraints

    x, y, z, w, v = range(5)  # skeleton x - z - y, z - w, w - v; x and y apart given nothing, the rest given z, w
    edges = frozenset(map(frozenset, [(x, z), (y, z), (z, w), (w, v)]))
    separated = {frozenset((x, y)): (), frozenset((x, w)): (z,), frozenset((y, w)): (z,),
                 frozenset((z, v)): (w,), frozenset((x, v)): (w,), frozenset((y, v)): (w,)}
    parents = orient(5, Skeleton(edges, separated, 0), Constraints())
    assert parents == [set(), set(), {x, y}, {z}, {w}]  # x -> z <- y, then z -> w and w -> v by rule 1
    # without the collider (z separates x and y) nothing is implied: a DAG of the class, with no new collider
    separated[frozenset((x, y))] = (z,)
    parents = orient(5, Skeleton(edges, separated, 0), Constraints())
    assert all(len(ps) <= 1 for ps in parents) and sum(map(len, parents)) == 4
