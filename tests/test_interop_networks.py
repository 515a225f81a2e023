"""Networks in and out of pgmpy and pyAgrum keep names, states and float64 probabilities exactly."""

from __future__ import annotations

import functools
import gzip
import sys
import warnings

import numpy as np
import pytest

import bprog
from bprog.forms import Scope, Table, Uniform
from bprog.interop import MissingExtra, example_network, example_networks, load_network
from bprog.interop.files import LossyReadWarning
from bprog.interop.networks import Node, RescaledWarning, program_from_nodes
from bprog.api import load_any
from bprog.program import Program
from bprog.variables import Variable

REASON = "needs the optional extra: pip install 'bprog[interop]'"
with warnings.catch_warnings():  # pyAgrum's SWIG layer warns on import (and crashes if that is an error)
    warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
    pgmpy_readwrite = pytest.importorskip("pgmpy.readwrite", reason=REASON)
    gum = pytest.importorskip("pyagrum", reason=REASON)

# The shipped networks up to hailfinder (pgmpy's BIF reader takes about half a second each).
SMALL = ("asia", "cancer", "earthquake", "sachs", "survey", "child", "insurance", "alarm", "hailfinder")


@functools.lru_cache(maxsize=None)
def pgmpy_model(name: str):
    text = gzip.decompress(example_network(name).read_bytes()).decode()
    return pgmpy_readwrite.BIFReader(string=text).get_model()


def same_cpds(a, b) -> None:
    assert list(a.nodes()) == list(b.nodes())
    assert set(a.edges()) == set(b.edges())
    for node in a.nodes():
        x, y = a.get_cpds(node), b.get_cpds(node)
        assert x.variables == y.variables, node
        assert x.state_names == y.state_names, node
        assert x.values.dtype == y.values.dtype == np.float64
        assert np.array_equal(x.values, y.values), node  # bit for bit


@pytest.mark.parametrize("name", SMALL)
def test_pgmpy_round_trip_keeps_every_table(name):
    model = pgmpy_model(name)
    program = bprog.from_pgmpy(model, name=name)
    assert list(program.variables) == list(model.nodes())
    back = bprog.to_pgmpy(program)
    assert back.check_model()
    same_cpds(model, back)


@pytest.mark.parametrize("name", ["asia", "child", "alarm", "hailfinder"])
def test_pyagrum_round_trip_keeps_every_table(name):
    program = bprog.from_pgmpy(pgmpy_model(name), name=name)
    bn = bprog.to_pyagrum(program)
    again = bprog.from_pyagrum(bn)
    assert again.name == name
    assert list(again.variables) == list(program.variables)
    for a, b in zip(program.terms, again.terms):
        assert a.scope == b.scope
        assert np.array_equal(a.probs, b.probs)


def test_pyagrum_tables_hold_the_right_numbers_cell_by_cell():
    """Checks the axis order through pyAgrum's own instantiations, not through toarray()."""
    program = bprog.from_pgmpy(pgmpy_model("alarm"))
    bn = bprog.to_pyagrum(program)
    for form in program.terms:
        cpt = bn.cpt(form.scope.left[0].name)
        inst = gum.Instantiation(cpt)
        inst.setFirst()
        while not inst.end():
            index = tuple(inst.val(inst.pos(bn.variable(v.name))) for v in form.scope.right + form.scope.left)
            assert cpt.get(inst) == form.probs[index]
            inst.inc()


def test_child_states_with_a_slash_survive():
    program = bprog.from_pgmpy(pgmpy_model("child"))
    assert "Asy/Patch" in program.variables["LungParench"].values or any(
        "Asy/Patch" in v.values for v in program.variables.values())


def test_numeric_states_stay_numbers_and_sorted_ones_become_integer_variables():
    x = Variable("X", (0, 1, 2))
    y = Variable("Y", ("lo", "hi"))
    z = Variable("Z", (3, 1))  # not increasing: pyAgrum would sort an integer variable, so labels
    terms = (
        Table(Scope((x,)), np.array([0.2, 0.3, 0.5])),
        Table(Scope((y,), (x,)), np.array([[0.1, 0.9], [0.5, 0.5], [1.0, 0.0]])),
        Uniform(Scope((z,), (y,))),
    )
    program = Program("mixed", {"X": x, "Y": y, "Z": z}, terms)
    bn = bprog.to_pyagrum(program)
    assert bn.variable("X").varType() == gum.VarType_INTEGER
    assert bn.variable("Z").labels() == ("3", "1")
    back = bprog.from_pyagrum(bn)
    assert back.variables["X"].values == (0, 1, 2)
    assert back.variables["Z"].values == ("3", "1")
    assert np.array_equal(back.terms[2].probs, np.full((2, 2), 0.5))
    model = bprog.to_pgmpy(program)
    assert model.get_cpds("X").state_names["X"] == [0, 1, 2]
    assert bprog.from_pgmpy(model).variables["X"].values == (0, 1, 2)


def test_a_term_with_two_left_variables_cannot_be_exported():
    a, b = Variable("A", ("0", "1")), Variable("B", ("0", "1"))
    program = Program("joint", {"A": a, "B": b}, (Table(Scope((a, b)), np.full((2, 2), 0.25)),))
    with pytest.raises(bprog.BprogError, match="one variable per table; P\\(A B\\) has 2"):
        bprog.to_pgmpy(program)


def test_nodes_are_checked_with_messages_naming_the_term():
    ok = Node("A", ("x", "y"), (), np.array([0.5, 0.5]))
    with pytest.raises(bprog.BprogError, match=r"P\(B \| A\): probabilities sum to 0.9, not 1 at A=y"):
        program_from_nodes("n", [ok, Node("B", ("u", "v"), ("A",), np.array([[0.5, 0.5], [0.4, 0.5]]))])
    with pytest.warns(RescaledWarning, match=r"P\(B \| A\): 1 of 2 rows do not sum to 1 .*0.999"):
        program = program_from_nodes("n", [ok, Node("B", ("u", "v"), ("A",), np.array([[0.5, 0.5], [0.333, 0.666]]))])
    assert program.terms[1].probs[1].tolist() == [1 / 3, 2 / 3]
    assert program.terms[1].probs[0].tolist() == [0.5, 0.5]  # rows within tolerance are kept as given
    with pytest.raises(bprog.BprogError, match="unknown parent 'C'"):
        program_from_nodes("n", [ok, Node("B", ("u",), ("C",), np.ones((2, 1)))])
    with pytest.raises(bprog.BprogError, match="cycle"):
        program_from_nodes("n", [Node("A", ("x",), ("B",), np.ones((1, 1))), Node("B", ("u",), ("A",), np.ones((1, 1)))])
    with pytest.raises(bprog.BprogError, match="state x appears twice"):
        program_from_nodes("n", [Node("A", ("x", "x"), (), np.array([0.5, 0.5]))])


def test_example_networks_are_the_bnlearn_ones_and_a_wrong_name_lists_them():
    names = example_networks()
    assert {"asia", "alarm", "child", "insurance", "hailfinder", "win95pts", "water", "andes",
            "pathfinder", "munin"} <= set(names)
    assert example_network("alarm").name == "alarm.bif.gz"
    with pytest.raises(bprog.BprogError, match="no example network 'alarmm'; available: alarm, andes, asia"):
        example_network("alarmm")


# -- files -------------------------------------------------------------------
@pytest.fixture(scope="module")
def alarm():
    return bprog.from_pgmpy(pgmpy_model("alarm"), name="alarm")


def same_program(a, b, exact=True) -> None:
    """Same variables, states and tables, whatever the order of the variables and of each term's parents."""
    assert a.variables == b.variables
    for x in a.terms:
        y = b.term_for(x.scope.left[0].name)
        parents = [v.name for v in y.scope.right]
        assert sorted(parents) == sorted(v.name for v in x.scope.right)
        y_probs = np.transpose(y.probs, [parents.index(v.name) for v in x.scope.right] + [len(parents)])
        if exact:
            assert np.array_equal(x.probs, y_probs), x.scope.text()
        else:
            np.testing.assert_allclose(x.probs, y_probs, rtol=1e-6, atol=1e-7)


def test_load_any_reads_the_compressed_example_exactly(alarm):
    program = load_any(example_network("alarm"))
    assert program.name == "alarm" and program.source.endswith("alarm.bif.gz")
    same_program(alarm, program)


@pytest.mark.parametrize("suffix", [".bifxml", ".xmlbif", ".xdsl"])
def test_xml_formats_written_by_pgmpy_read_back_exactly(alarm, tmp_path, suffix):
    model = bprog.to_pgmpy(alarm)
    path = tmp_path / f"alarm{suffix}"
    writer = pgmpy_readwrite.XDSLWriter if suffix == ".xdsl" else pgmpy_readwrite.XMLBIFWriter
    writer(model).write(str(path))
    same_program(alarm, load_any(path))


def load_recording_warnings(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        program = load_any(path)
    return program, {w.category for w in caught}


def test_net_written_by_pgmpy_reads_back_through_pgmpy(alarm, tmp_path):
    net = tmp_path / "alarm.net"
    pgmpy_readwrite.NETWriter(bprog.to_pgmpy(alarm)).write(str(net))
    program, warned = load_recording_warnings(net)  # pgmpy's NET writer prints four decimals
    assert LossyReadWarning not in warned
    same_program(alarm, program, exact=False)


def test_dsl_is_read_by_pyagrum_only_and_says_it_rounds(alarm, tmp_path):
    path = tmp_path / "alarm.dsl"
    gum.saveBN(bprog.to_pyagrum(alarm), str(path))  # pyAgrum writes six significant digits
    program, warned = load_recording_warnings(path)
    assert warned == {LossyReadWarning, RescaledWarning}
    renamed = {name: program.variables[name] for name in alarm.variables}  # pyAgrum orders DSL nodes its own way
    assert renamed == dict(alarm.variables)
    for form in alarm.terms:  # parents with their axes the right way round, numbers to six digits
        other = program.term_for(form.scope.left[0].name)
        parents = [v.name for v in other.scope.right]
        probs = np.transpose(other.probs, [parents.index(v.name) for v in form.scope.right] + [len(parents)])
        np.testing.assert_allclose(probs, form.probs, atol=2e-6)


def test_standard_uai_reads_through_pyagrum_with_pgmpy_names(tmp_path):
    asia = bprog.from_pgmpy(pgmpy_model("asia"))
    path = tmp_path / "asia.uai"
    gum.saveBN(bprog.to_pyagrum(asia), str(path))
    program, warned = load_recording_warnings(path)
    assert LossyReadWarning in warned
    assert list(program.variables) == [f"var_{i}" for i in range(8)]  # a UAI file has no names
    assert all(v.values == (0, 1) for v in program.variables.values())
    renamed = {f"var_{i}": name for i, name in enumerate(asia.variables)}
    for form in program.terms:
        original = asia.term_for(renamed[form.scope.left[0].name])
        assert [renamed[v.name] for v in form.scope.right] == [v.name for v in original.scope.right]
        np.testing.assert_allclose(form.probs, original.probs, rtol=1e-6)


def test_pgmpys_own_uai_layout_is_caught_by_the_table_checks(tmp_path):
    """pgmpy writes UAI tables child-major; read as the standard says, asia's rows no longer sum to 1."""
    path = tmp_path / "asia.uai"
    pgmpy_readwrite.UAIWriter(bprog.to_pgmpy(bprog.from_pgmpy(pgmpy_model("asia")))).write(str(path))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LossyReadWarning)
        with pytest.raises(bprog.BprogError, match=r"asia.uai: P\(var_\d \| var_\d\): probabilities sum to 1.09999"):
            load_any(path)


def test_unreadable_and_unknown_files_say_why(tmp_path):
    bad = tmp_path / "broken.bif"
    bad.write_text("network x { }\nvariable A { type discrete [ 2 ] { a, b }; }\nprobability ( A ) { table 0.5 ;")
    with pytest.raises(bprog.SpecError, match=r"broken.bif: cannot read the network: pgmpy BIFReader: .*; pyAgrum"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load_network(bad)
    with pytest.raises(bprog.SpecError, match="no such file"):
        load_any(tmp_path / "missing.bif")
    (tmp_path / "x.txt.gz").write_bytes(gzip.compress(b"hello"))
    with pytest.raises(bprog.SpecError, match="NAME.SUFFIX.gz"):
        load_any(tmp_path / "x.txt.gz")


def test_the_loader_underneath_takes_its_assembly_explicitly_so_it_cannot_be_called_without_the_network_loaders():
    from bprog import loading
    from bprog.api import ASSEMBLY
    from bprog.assembly import BASIC

    asia = example_network("asia")
    with pytest.raises(TypeError, match="assembly"):  # docs/interop.md once sent users here with a FilePolicy only
        loading.load_any(asia, bprog.FilePolicy.make())
    with pytest.raises(bprog.SpecError, match=r"unknown file type '\.gz'; valid: \.yaml, \.yml$"):
        loading.load_any(asia, assembly=BASIC)  # the basic assembly reads specs only
    assert loading.load_any(asia, assembly=ASSEMBLY).variables == load_any(asia).variables


def test_a_missing_library_names_the_install_command(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pyagrum", None)  # import pyagrum now raises ImportError
    with pytest.raises(MissingExtra, match=r"to_pyagrum needs pyAgrum, which is not installed: pip install 'bprog\[interop\]'"):
        bprog.to_pyagrum(bprog.from_pgmpy(pgmpy_model("asia")))
    path = tmp_path / "a.dsl"
    path.write_text("net a {}")
    with pytest.raises(bprog.BprogError, match=r"pip install 'bprog\[interop\]'"):
        load_any(path)


def test_importing_bprog_imports_neither_library():
    import subprocess

    code = ("import sys, bprog, bprog.interop, bprog.loading; "
            "assert not {'pgmpy', 'pyagrum'} & set(sys.modules), sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)
