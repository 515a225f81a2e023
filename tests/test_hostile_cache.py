"""The program cache against hostile folders and entries (issue 24): nobody else's folder is used, a link is
followed again on every cached load, a malformed entry is rebuilt, and pruning removes only bprog's files.

Each test has a cache folder of its own (``BPROG_CACHE_DIR``); the tests run as root in the project's
machines, which is how a folder of another owner is made (``os.chown``); elsewhere those cases are skipped.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import bprog
from bprog import cache as cache_module
from bprog.cache import folder as folder_module
from bprog.cache.entry import MAGIC, Entry, pack, unpack
from bprog.files import bytes_digest

from conftest import ROOT, SPECS, run_cli

SPRINKLER = SPECS / "examples" / "sprinkler.yaml"
OTHER_USER = 65534  # nobody
as_root = pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="os.chown needs root")


@pytest.fixture(autouse=True)
def say_again():
    """Each test's process-wide "said once" starts afresh (the message is said once per folder and reason)."""
    folder_module._say_once.cache_clear()


@pytest.fixture
def folder(tmp_path, monkeypatch) -> Path:
    """A cache folder of this test's own (not made yet: bprog makes it)."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("BPROG_CACHE_DIR", str(cache))
    return cache


def the_entry(folder: Path) -> Path:
    [entry] = folder.glob("*.bpc")
    return entry


def cloudy(capsys) -> tuple[str, str]:
    """P(Cloudy=yes) as `bprog ask sprinkler.yaml "P(Cloudy)"` prints it, and what it said on stderr."""
    status, out, err = run_cli(capsys, "ask", str(SPRINKLER), "P(Cloudy)")
    assert status == 0, err
    [yes] = [line.split()[1] for line in out.splitlines() if line.startswith("yes")]
    return yes, err


def reseal(entry: Path, change) -> None:
    """Edit the entry's first array with ``change`` and write it back with its SHA-256 computed again, as the
    audit did: the seal is right, the numbers are not the spec's."""
    unpacked = unpack(entry.read_bytes())
    arrays = list(unpacked.arrays)
    arrays[0] = change(arrays[0])
    entry.write_bytes(pack(Entry(unpacked.key, unpacked.files, unpacked.tree, arrays)))


def poisoned(folder: Path, capsys) -> Path:
    """The sprinkler's entry, P(Cloudy) edited to [0.01, 0.99] and re-sealed."""
    assert cloudy(capsys) == ("0.500", "")
    entry = the_entry(folder)
    reseal(entry, lambda probs: np.array([0.01, 0.99]))
    return entry


# -- whose folder ----------------------------------------------------------------
def test_a_resealed_entry_in_your_own_folder_is_yours(folder, capsys):
    """The trust boundary (docs/security.md): only you can write a folder the cache uses, so an entry there is
    yours, as your specs are. This is what makes the next tests' refusals the ownership rule's doing."""
    poisoned(folder, capsys)
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    assert cloudy(capsys) == ("0.990", "")


@as_root
@pytest.mark.parametrize("how", ["another owner", "mode 0777", "group-writable", "a folder above it 0777",
                                 "a folder above it of another owner"])
def test_a_resealed_entry_in_a_folder_others_can_write_is_not_used(how, folder, capsys):
    entry = poisoned(folder, capsys)
    data = entry.read_bytes()
    target = folder if "above" not in how else folder.parent
    if "owner" in how:
        os.chown(target, OTHER_USER, OTHER_USER)
    else:
        os.chmod(target, 0o777 if "0777" in how else 0o770)
    yes, err = cloudy(capsys)
    assert yes == "0.500"
    above = f"{folder.parent}, a folder above it,"
    why = {"another owner": f"it belongs to user {OTHER_USER}, not to you (user 0)",
           "mode 0777": "it can be written by other users (mode 0777)",
           "group-writable": "it can be written by other users (mode 0770)",
           "a folder above it 0777": f"{above} can be written by other users (mode 0777)",
           "a folder above it of another owner": f"{above} belongs to user {OTHER_USER}, not to you (user 0)"}[how]
    assert err == (f"bprog: not using the program cache {folder}: {why}; give one of your own (BPROG_CACHE_DIR), "
                   "or set BPROG_CACHE=0 to turn it off and silence this\n")
    assert cloudy(capsys) == ("0.500", "")  # said once per process
    assert entry.read_bytes() == data  # neither used nor written


@as_root
@pytest.mark.parametrize("how", ["another owner", "writable by others"])
def test_an_entry_others_can_write_is_not_used_even_in_your_folder(how, folder, capsys):
    entry = poisoned(folder, capsys)
    if how == "another owner":
        os.chown(entry, OTHER_USER, OTHER_USER)
    else:
        os.chmod(entry, 0o666)
    assert cloudy(capsys) == ("0.500", "")
    assert stat.S_IMODE(entry.stat().st_mode) == 0o600 and entry.stat().st_uid == os.getuid()  # bprog's own again


def test_a_sticky_folder_above_is_fine_and_what_bprog_makes_is_0700(tmp_path, monkeypatch, capsys):
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o1777)  # as /tmp: nobody may rename what another made in it
    monkeypatch.setenv("BPROG_CACHE_DIR", str(shared / "a" / "b" / "cache"))
    assert cloudy(capsys) == ("0.500", "")
    for made in ("a", "a/b", "a/b/cache"):
        assert stat.S_IMODE((shared / made).stat().st_mode) == 0o700, made
    entry = the_entry(shared / "a" / "b" / "cache")
    assert stat.S_IMODE(entry.stat().st_mode) == 0o600
    assert cloudy(capsys) == ("0.500", "")


def test_bprog_cache_dir_tmp_is_not_used(monkeypatch, capsys):
    """/tmp is everyone's: the cache is off (said once), nothing is written or pruned there."""
    monkeypatch.setenv("BPROG_CACHE_DIR", "/tmp")
    before = sorted(os.listdir("/tmp"))
    yes, err = cloudy(capsys)
    assert yes == "0.500" and err.count("\n") == 1
    assert err.startswith("bprog: not using the program cache /tmp: it can be written by other users (mode 1777)")
    assert err.strip() in (ROOT / "docs" / "loading.md").read_text()  # the doc shows it as it is
    assert cloudy(capsys) == ("0.500", "")
    assert not {name for name in os.listdir("/tmp") if name.endswith(".bpc")} - set(before)


def test_bprog_cache_0_silences_it(monkeypatch, capsys):
    monkeypatch.setenv("BPROG_CACHE_DIR", "/tmp")
    monkeypatch.setenv("BPROG_CACHE", "0")
    assert cloudy(capsys) == ("0.500", "")


# -- links are followed again ------------------------------------------------------
def two_level(tmp_path: Path) -> tuple[Path, Path]:
    """main.yaml asks P(A) of sub.yaml, a link to a.yaml (P(A=y) = 0.9); b.yaml says 0.1."""
    project = tmp_path / "project"
    project.mkdir()
    for name, p in (("a.yaml", 0.9), ("b.yaml", 0.1)):
        (project / name).write_text(f"variables: {{A: [x, y]}}\ndecomposition: [P(A)]\n"
                                    f"forms: {{P(A): {{table: [{1 - p:.1f}, {p:.1f}]}}}}\n")
    (project / "sub.yaml").symlink_to("a.yaml")
    (project / "main.yaml").write_text("variables: {B: [x, y]}\ndecomposition: [P(B)]\n"
                                       "forms: {P(B): {question: {spec: sub.yaml, ask: P(A), rename: {A: B}}}}\n")
    return project / "main.yaml", project / "sub.yaml"


def asked(spec: Path, **options) -> float:
    return round(float(bprog.load(spec, **options).ask("P(B)").probs[1]), 3)


def test_a_re_pointed_link_is_seen(tmp_path, folder):
    main, link = two_level(tmp_path)
    assert asked(main) == 0.9 and asked(main) == 0.9  # built, then from the cache
    link.unlink()
    link.symlink_to("b.yaml")
    assert asked(main) == asked(main, cache=False) == 0.1
    link.unlink()
    shutil.copy(link.parent / "a.yaml", link)  # the link replaced by a file
    assert asked(main) == asked(main, cache=False) == 0.9
    (link.parent / "a.yaml").write_text((link.parent / "b.yaml").read_text())  # the file it was, changed
    assert asked(main) == 0.9  # the copy is what the spec names now


def test_a_link_re_pointed_outside_the_folder_is_refused_as_a_fresh_load_refuses_it(tmp_path, folder):
    main, link = two_level(tmp_path)
    outside = tmp_path / "elsewhere.yaml"
    shutil.copy(link.parent / "a.yaml", outside)  # the same bytes: only where the link leads differs
    assert asked(main) == 0.9
    link.unlink()
    link.symlink_to(outside)
    with pytest.raises(bprog.FileError) as fresh:
        bprog.load(main, cache=False)
    with pytest.raises(bprog.FileError) as cached:
        bprog.load(main)
    assert str(cached.value) == str(fresh.value)
    assert "is outside the spec's folder (it leads to" in str(fresh.value)
    assert asked(main, allow_paths=[tmp_path]) == 0.9  # allowed, it is read (and cached) again


def test_a_re_pointed_data_link_is_learned_again(tmp_path, folder):
    examples = tmp_path / "examples"
    shutil.copytree(SPECS / "examples", examples)
    data = examples / "data"
    original = (data / "sensor.csv").read_text().splitlines()
    moved = [original[0]] + [",".join(row[:2] + [str(min(int(row[2]) + 300, 1023))] + row[3:])
                             for row in (line.split(",") for line in original[1:])]  # Px0 readings moved up
    (data / "moved.csv").write_text("\n".join(moved) + "\n")
    (data / "sensor.csv").rename(data / "kept.csv")
    (data / "sensor.csv").symlink_to("kept.csv")
    spec = examples / "robot.yaml"

    def px0_means(**options):
        program = bprog.load(spec, **options)
        return next(t for t in program.terms if t.scope.left[0].name == "Px0").mean.ravel().tolist()

    before = px0_means()
    assert px0_means() == before  # from the cache
    (data / "sensor.csv").unlink()
    (data / "sensor.csv").symlink_to("moved.csv")
    after = px0_means()
    assert after == px0_means(cache=False) and after != before


# -- malformed entries are rebuilt -----------------------------------------------------
def edit_body(data: bytes, change) -> bytes:
    """The entry with its JSON body replaced by ``change(body)`` (a dict, or the body's text) and sealed again."""
    start = len(MAGIC) + 64
    length = int.from_bytes(data[start:start + 8], "little")
    body, blob = json.loads(data[start + 8:start + 8 + length]), data[start + 8 + length:]
    new = change(body)
    text = (new if isinstance(new, str) else json.dumps(new)).encode("utf-8")
    rest = len(text).to_bytes(8, "little") + text + blob
    return MAGIC + bytes_digest(rest).encode("ascii") + rest


def array_layout(index: int, dtype=None, shape=None):
    def change(body):
        if dtype is not None:
            body["arrays"][index][0] = dtype
        if shape is not None:
            body["arrays"][index][1] = shape
        return body
    return change


def deep(body) -> str:
    marker = json.dumps({**body, "program": "@"})
    return marker.replace('"@"', "[" * 200_000 + "]" * 200_000)


def first_table(change):
    return lambda data: pack(_with_first_array(unpack(data), change))


def _with_first_array(entry: Entry, change) -> Entry:
    return Entry(entry.key, entry.files, entry.tree, [change(entry.arrays[0]), *entry.arrays[1:]])


def term_class(name: str):
    def change(body):
        body["program"]["terms"][0]["c"] = name
        return body
    return change


def twice_on_the_left(body):
    body["program"]["terms"][1] = body["program"]["terms"][0]
    return body


def domain_twice(body):
    body["program"]["variables"][0]["f"]["values"] = {"t": ["no", "no"]}
    return body


CORRUPTIONS = {
    "truncated": lambda data: data[: len(data) // 2],
    "random bytes": lambda data: os.urandom(len(data)),
    "empty": lambda data: b"",
    "wrong version": lambda data: b"bprog-cache 1\n" + data[len(MAGIC):],
    "format 1 in the body": lambda data: edit_body(data, lambda body: {**body, "format": 1}),
    "wrong shape": lambda data: edit_body(data, array_layout(0, shape=[1, 2])),
    "70 dimensions": lambda data: edit_body(data, array_layout(0, shape=[1] * 70)),
    "dtype <U0": lambda data: edit_body(data, array_layout(0, dtype="<U0")),
    "dtype big-endian": lambda data: edit_body(data, array_layout(0, dtype=">f8")),
    "dtype object": lambda data: edit_body(data, array_layout(0, dtype="|O")),
    "JSON nested 200,000 deep": lambda data: edit_body(data, deep),
    "NaN": first_table(lambda probs: np.array([np.nan, 0.5])),
    "inf": first_table(lambda probs: np.array([np.inf, 0.5])),
    "negative": first_table(lambda probs: np.array([-0.5, 1.5])),
    "not summing to 1": first_table(lambda probs: np.array([0.5, 0.6])),
    "integers": first_table(lambda probs: np.array([0, 1])),
    "another length": first_table(lambda probs: np.array([0.2, 0.3, 0.5])),
    "a term of another class": lambda data: edit_body(data, term_class("bprog.variables.Variable")),
    "a variable on two left sides": lambda data: edit_body(data, twice_on_the_left),
    "a domain with a value twice": lambda data: edit_body(data, domain_twice),
    "a key of other files": lambda data: pack(Entry("0" * 64, *(lambda e: (e.files, e.tree, e.arrays))(
        unpack(data)))),
}


@pytest.fixture
def fresh_sprinkler():
    program = bprog.load(SPRINKLER, cache=False)
    return {q: program.ask(q).probs.tolist() for q in ("P(Cloudy)", "P(Rain | Wet=wet)", "P(Wet | Sprinkler=yes)")}


def answers(program) -> dict:
    return {q: program.ask(q).probs.tolist() for q in ("P(Cloudy)", "P(Rain | Wet=wet)", "P(Wet | Sprinkler=yes)")}


@pytest.mark.parametrize("corruption", list(CORRUPTIONS))
def test_a_malformed_entry_is_rebuilt(corruption, folder, fresh_sprinkler, capsys):
    bprog.load(SPRINKLER)
    entry = the_entry(folder)
    good = entry.read_bytes()
    entry.write_bytes(CORRUPTIONS[corruption](good))
    assert answers(bprog.load(SPRINKLER)) == fresh_sprinkler
    assert entry.read_bytes() == good  # rebuilt and stored again
    entry.write_bytes(CORRUPTIONS[corruption](good))
    status, out, err = run_cli(capsys, "ask", str(SPRINKLER), "P(Rain | Wet=wet)")
    assert (status, err) == (0, "") and re.search(r"yes\s+0\.708", out)


def patched(data: bytes, position: float, patch: bytes, seal: bool) -> bytes:
    """``patch`` written over the entry's bytes after its seal at ``position`` (0 to 1); sealed again if
    ``seal``."""
    start = len(MAGIC) + 64
    at = start + int(position * (len(data) - start))
    rest = (data[start:at] + patch + data[at + len(patch):])[: len(data) - start]
    return MAGIC + (bytes_digest(rest).encode("ascii") if seal else data[len(MAGIC):start]) + rest


def field_of_first(class_suffix: str, path: str, change):
    """An entry's change: the array at ``path`` (``mean``, ``provenance.cell_counts``) of its first term whose
    class name ends with ``class_suffix``, replaced by ``change(array)``."""
    def corrupt(data: bytes) -> bytes:
        entry = unpack(data)
        term = next(t for t in entry.tree["terms"] if t["c"].endswith(class_suffix))
        for name in path.split("."):
            term = term["f"][name] if "f" in term else term[name]
        arrays = list(entry.arrays)
        arrays[term["a"]] = change(arrays[term["a"]])
        return pack(Entry(entry.key, entry.files, entry.tree, arrays, entry.named))
    return corrupt


FAMILIES = {
    "deterministic index out of the domain": ("dice.yaml", ".Deterministic", "index", lambda a: a + 100),
    "deterministic index of floats": ("dice.yaml", ".Deterministic", "index", lambda a: a.astype(float)),
    "gaussian mean NaN": ("fusion.yaml", ".Gaussian", "mean", lambda a: a * np.nan),
    "gaussian covariance not positive": ("fusion.yaml", ".Gaussian", "cov", lambda a: -a),
    "gaussian mean of another shape": ("fusion.yaml", ".Gaussian", "mean", lambda a: a.ravel()[:1]),
    "learned counts negative": ("robot.yaml", ".LearnedGaussian", "provenance.cell_counts", lambda a: a - 10**6),
    "sub-question log-probabilities over 0": ("maps/copy.yaml", ".SubQuestion", "values", lambda a: a + 1.0),
    "sub-question NaN": ("maps/copy.yaml", ".SubQuestion", "values", lambda a: a * np.nan),
}


def log_tables(program) -> list:
    tables = []
    for term in program.terms:
        try:
            tables.append(term.log_table.tolist())
        except bprog.NotLearnedError:
            tables.append(None)
    return tables


@pytest.mark.parametrize("corruption", list(FAMILIES))
def test_a_malformed_form_of_any_family_is_rebuilt(corruption, folder):
    name, cls, path, change = FAMILIES[corruption]
    spec = SPECS / "examples" / name
    fresh = log_tables(bprog.load(spec, cache=False))
    bprog.load(spec)
    entry = the_entry(folder)
    good = entry.read_bytes()
    entry.write_bytes(field_of_first(cls, path, change)(good))
    assert entry.read_bytes() != good
    assert log_tables(bprog.load(spec)) == fresh
    assert entry.read_bytes() == good


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(position=st.floats(0, 1, exclude_max=True), patch=st.binary(min_size=1, max_size=8))
def test_changed_bytes_give_the_fresh_answer_and_never_an_internal_error(position, patch, folder, fresh_sprinkler,
                                                                           capsys):
    """Bytes anywhere after the seal overwritten: the entry is rebuilt. Sealed again, the change may make
    another program that is whole (a label spelled otherwise: the trust boundary, see
    test_a_resealed_entry_in_your_own_folder_is_yours), but never a load that fails or an internal error."""
    for left in folder.glob("*.bpc"):  # the folder is the test's, not the example's: start from a fresh entry
        left.unlink()
    bprog.load(SPRINKLER)
    entry = the_entry(folder)
    data = entry.read_bytes()
    entry.write_bytes(patched(data, position, patch, seal=False))
    assert answers(bprog.load(SPRINKLER)) == fresh_sprinkler
    entry.write_bytes(patched(data, position, patch, seal=True))
    program = bprog.load(SPRINKLER)
    try:
        got = answers(program)
    except bprog.BprogError:
        return  # a question naming a label the edited program spells otherwise: a located error
    for question, probs in fresh_sprinkler.items():
        np.testing.assert_allclose(np.ravel(got[question]), np.ravel(probs), atol=1e-5, err_msg=question)
    status, _, err = run_cli(capsys, "ask", str(SPRINKLER), "P(Rain | Wet=wet)")
    assert status in (0, 2) and "internal error" not in err


# -- pruning touches only bprog's files ---------------------------------------------------
def test_pruning_leaves_files_bprog_did_not_write(tmp_path, monkeypatch, capsys):
    mine = tmp_path / "mine"
    mine.mkdir(mode=0o700)
    now = time.time()
    for name, age in (("report.tmp", 2 * 3600), ("thesis.bpc", 40 * 86400), (".thesis.bpc.1234.tmp", 2 * 3600)):
        (mine / name).write_text("my work\n")
        os.utime(mine / name, (now - age, now - age))
    monkeypatch.setenv("BPROG_CACHE_DIR", str(mine))
    assert cloudy(capsys) == ("0.500", "")  # a miss: the entry is written, then the folder pruned
    assert sorted(p.name for p in mine.iterdir() if not p.name.endswith(".bpc") or p.name == "thesis.bpc") == \
        [".thesis.bpc.1234.tmp", "report.tmp", "thesis.bpc"]
    assert len(list(mine.glob("*.bpc"))) == 2


def test_pruning_keeps_within_its_bounds_and_the_docs_say_them():
    """The defaults docs/loading.md and docs/security.md state are the code's."""
    assert cache_module.MAX_BYTES == 256 * 1024**2 and cache_module.MAX_AGE_DAYS == 30
    assert folder_module.TEMPORARY_AGE == 3600 and folder_module.SILENCE == "BPROG_CACHE=0"
    for doc in ("loading.md", "security.md"):
        text = " ".join((ROOT / "docs" / doc).read_text().split())
        for claim in ("unused for 30 days", "at most 256 MiB", "after an hour", "0700", "0600", "BPROG_CACHE=0"):
            assert claim in text, (doc, claim)
    assert "\n## The program cache\n" in (ROOT / "docs" / "security.md").read_text()


def test_a_program_whose_terms_form_a_cycle_is_not_one_a_build_makes():
    """What the reader refuses is refused in an entry too (verify_program; a build never makes one)."""
    from bprog.cache.codec import BadEntry
    from bprog.cache.verify import verify_program
    from bprog.forms import Table
    from bprog.forms.base import Scope
    from bprog.variables import Variable

    a, b = Variable("A", ("x", "y")), Variable("B", ("x", "y"))
    half = np.full((2, 2), 0.5)
    looped = bprog.Program("loop", {"A": a, "B": b}, (Table(Scope((a,), (b,)), half), Table(Scope((b,), (a,)), half)))
    with pytest.raises(BadEntry, match="cycle"):
        verify_program(looped)
    chained = bprog.Program("chain", {"A": a, "B": b}, (Table(Scope((a,)), half[0]), Table(Scope((b,), (a,)), half)))
    assert verify_program(chained) is chained
