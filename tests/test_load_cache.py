"""The program cache (bprog.cache): a cached load is the program a fresh build gives, and never a stale one.

Every test of the suite already loads through a cache in a temporary folder
(conftest's ``_program_cache``); these tests each use a folder of their own,
so what they count is what they did.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog import spec as spec_module
from bprog.api import cacheable
from bprog.cache import SUFFIX, ProgramCache, default_folder, prune
from bprog.cache.codec import BadEntry, Codec, Uncacheable
from bprog.cache.entry import MAGIC, Dependency, Entry, entry_key, pack, unpack
from bprog.files import SMALL_DIGEST, bytes_digest, text_digest
from bprog.forms import Table
from bprog.variables import Variable

from conftest import ROOT, SPECS, run_cli

# every spec of specs/ that loads alone (behaviours are koala's files; deaf.yaml is an example of an error;
# superposition.yaml needs the maps koala learns)
LOADABLE = sorted(str(p.relative_to(ROOT)) for p in SPECS.rglob("*.yaml")
                  if "behaviours" not in p.parts and p.name not in ("deaf.yaml", "superposition.yaml"))


@pytest.fixture
def folder(tmp_path, monkeypatch) -> Path:
    """A cache folder of this test's own."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("BPROG_CACHE_DIR", str(cache))
    return cache


@pytest.fixture
def no_build(monkeypatch):
    """Make reading a spec document fail: a load that succeeds then came from the cache."""

    def refuse(self):
        raise AssertionError(f"{self.source} was read and built, not taken from the cache")

    def set_on() -> None:
        monkeypatch.setattr(spec_module.SpecReader, "read", refuse)

    return set_on


def entries(folder: Path) -> list[Path]:
    return sorted(folder.glob(f"*{SUFFIX}")) if folder.exists() else []


# -- the same program --------------------------------------------------------
def same(a, b, where: str = "program") -> None:
    """``a`` and ``b`` hold the same values all the way down (arrays by dtype, shape and every entry)."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    elif isinstance(a, Variable) or isinstance(a, bprog.Program) or (dataclasses.is_dataclass(a)
                                                                      and not isinstance(a, type)):
        assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
        for f in dataclasses.fields(a):
            if f.name not in ("_compiled", "_index"):
                same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert type(a) is type(b) and list(a) == list(b), where
        for key in a:
            same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    else:
        assert type(a) is type(b) and (a == b or (a != a and b != b)), f"{where}: {a!r} vs {b!r}"


def same_answers(fresh, cached) -> None:
    """Every term's log table (where it has one) is the same, and so is a question on the whole program."""
    for i, (x, y) in enumerate(zip(fresh.terms, cached.terms)):
        try:
            table = x.log_table
        except bprog.NotLearnedError:
            with pytest.raises(bprog.NotLearnedError):
                y.log_table
            continue
        np.testing.assert_array_equal(table, y.log_table, err_msg=f"term {i}")


@pytest.mark.parametrize("path", LOADABLE)
def test_a_cached_program_is_the_program_built_afresh(path, folder, no_build):
    fresh = bprog.load(ROOT / path, cache=False)
    assert entries(folder) == []  # cache=False neither reads nor writes
    first = bprog.load(ROOT / path)
    assert len(entries(folder)) == 1
    no_build()
    cached = bprog.load(ROOT / path)
    for loaded in (first, cached):
        same(fresh, loaded)
        same_answers(fresh, loaded)
    assert cached.origin == fresh.origin and cached.extras == fresh.extras and cached.source == fresh.source


def test_the_koala_maps_answer_the_same_from_the_cache(folder, no_build, learned_koala):
    """A learned Koala map saved as a spec (learned gaussians with their provenance) answers the same cached."""
    path = folder.parent / "learned_map.yaml"
    learned_koala["plain"].save(path)
    fresh = bprog.load(path, cache=False)
    bprog.load(path)
    no_build()
    cached = bprog.load(path)
    same(fresh, cached)
    evidence = {f"Px{i}": 100 for i in range(16)}
    question = "P(Dir Prox | " + " ".join(evidence) + ")"
    np.testing.assert_array_equal(fresh.ask(question, **evidence).probs, cached.ask(question, **evidence).probs)


def test_the_oracle_agrees_with_a_cached_program(folder, no_build):
    from bprog.engine.oracle import enumerate_answer

    path = SPECS / "examples" / "diagnosis.yaml"
    bprog.load(path)
    no_build()
    cached = bprog.load(path)
    for name, text in cached.questions.items():
        parsed = cached.parse(text)
        if any(value is None for _, value in parsed.known):
            continue
        answer = cached.ask(text)
        evidence = {n: cached.variable(n).parse(v) for n, v in parsed.known}
        expected = enumerate_answer(cached, parsed.search, evidence)
        np.testing.assert_allclose(answer.probs.ravel(), np.ravel(expected), atol=1e-12, err_msg=name)


# -- never stale ---------------------------------------------------------------
def copy_examples(tmp_path: Path) -> Path:
    target = tmp_path / "examples"
    shutil.copytree(SPECS / "examples", target)
    return target


def test_an_edited_spec_is_built_again(tmp_path, folder):
    path = copy_examples(tmp_path) / "sprinkler.yaml"
    assert bprog.load(path).ask("P(Cloudy)").probs.tolist() == [0.5, 0.5]
    path.write_text(path.read_text().replace("P(Cloudy): {table: [0.5, 0.5]}", "P(Cloudy): {table: [0.3, 0.7]}"))
    after = bprog.load(path)
    assert after.ask("P(Cloudy)").probs.tolist() == [0.3, 0.7]
    same(bprog.load(path, cache=False), after)
    assert len(entries(folder)) == 2  # a new key; the old entry stays until it is pruned


def test_an_edited_data_file_is_learned_again(tmp_path, folder, no_build):
    examples = copy_examples(tmp_path)
    spec, data = examples / "robot.yaml", examples / "data" / "sensor.csv"
    before = bprog.load(spec)
    lines = data.read_text().splitlines()
    header, first = lines[0], lines[1].split(",")
    first[2] = str(int(first[2]) + 400)  # one Px0 reading moved: the learned mean of its cell moves
    data.write_text("\n".join([header, ",".join(first), *lines[2:]]) + "\n")
    after = bprog.load(spec)
    same(bprog.load(spec, cache=False), after)
    term = next(i for i, t in enumerate(before.terms) if t.scope.left[0].name == "Px0")
    assert not np.array_equal(before.terms[term].mean, after.terms[term].mean)
    no_build()
    same(after, bprog.load(spec))  # and the new program is the one cached now


def test_an_edited_sub_spec_is_asked_again(tmp_path, folder, write_spec):
    write_spec("variables: {A: [a, b]}\ndecomposition: [P(A)]\nforms: {P(A): {table: [0.3, 0.7]}}\n", "other.yaml")
    main = write_spec("variables: {B: [a, b]}\ndecomposition: [P(B)]\n"
                      "forms: {P(B): {question: {spec: other.yaml, ask: P(A), rename: {A: B}}}}\n", "main.yaml")
    assert bprog.load(main).ask("P(B)").probs.tolist() == pytest.approx([0.3, 0.7])
    write_spec("variables: {A: [a, b]}\ndecomposition: [P(A)]\nforms: {P(A): {table: [0.6, 0.4]}}\n", "other.yaml")
    assert bprog.load(main).ask("P(B)").probs.tolist() == pytest.approx([0.6, 0.4])


def test_a_file_the_policy_now_refuses_is_refused_on_a_cached_load(tmp_path, folder):
    """Loaded once with --allow-path, the cached program is not given to a load without it."""
    (tmp_path / "shared").mkdir()
    (tmp_path / "mine").mkdir()
    (tmp_path / "shared" / "other.yaml").write_text(
        "variables: {A: [a, b]}\ndecomposition: [P(A)]\nforms: {P(A): {table: [0.3, 0.7]}}\n")
    spec = tmp_path / "mine" / "main.yaml"
    spec.write_text("variables: {B: [a, b]}\ndecomposition: [P(B)]\n"
                    "forms: {P(B): {question: {spec: ../shared/other.yaml, ask: P(A), rename: {A: B}}}}\n")
    allowed = bprog.load(spec, allow_paths=[tmp_path / "shared"])
    assert len(entries(folder)) == 1
    with pytest.raises(bprog.FileError, match=r"main\.yaml:3: .*outside the spec's folder"):
        bprog.load(spec)
    same(allowed, bprog.load(spec, allow_paths=[tmp_path / "shared"]))


def test_a_smaller_limit_is_applied_on_a_cached_load(tmp_path, folder):
    spec = copy_examples(tmp_path) / "robot.yaml"
    bprog.load(spec)
    small = dataclasses.replace(bprog.DEFAULT_LIMITS, data_bytes=100)
    with pytest.raises(bprog.BprogError, match=r"robot\.yaml:\d+: .*data_bytes = 100"):
        bprog.load(spec, limits=small)


# -- never corrupt -------------------------------------------------------------
@pytest.mark.parametrize("damage", ["truncate", "flip", "empty", "garbage"])
def test_a_damaged_entry_is_rebuilt(damage, folder):
    path = SPECS / "examples" / "sensors.yaml"
    fresh = bprog.load(path, cache=False)
    bprog.load(path)
    [entry] = entries(folder)
    data = entry.read_bytes()
    damaged = {"truncate": data[: len(data) // 2], "flip": data[:-9] + bytes([data[-9] ^ 1]) + data[-8:],
               "empty": b"", "garbage": os.urandom(len(data))}[damage]
    entry.write_bytes(damaged)
    same(fresh, bprog.load(path))
    assert entry.read_bytes() == data  # rebuilt and stored again


def test_an_entry_that_names_another_class_is_not_trusted(folder):
    """A well-formed entry (its digest right) asking for a class the codec does not write is refused."""
    path = SPECS / "examples" / "sensors.yaml"
    fresh = bprog.load(path, cache=False)
    bprog.load(path)
    [file] = entries(folder)
    entry = unpack(file.read_bytes())
    tree = dict(entry.tree)
    tree["terms"] = [{"c": "os.system", "f": {"command": "true"}}] + list(tree["terms"][1:])
    file.write_bytes(pack(Entry(entry.key, entry.files, tree, entry.arrays)))
    with pytest.raises(BadEntry, match="not one the codec writes"):
        Codec(cacheable()).decode(tree, entry.arrays)
    same(fresh, bprog.load(path))


def test_unpack_checks_the_seal_and_the_arrays_and_the_key_covers_every_file():
    arrays = [np.arange(6.0).reshape(2, 3), np.array(["a", "bc"]), np.zeros((0, 2), dtype=np.intp)]
    data = pack(Entry("k", (Dependency("/a/b.csv", "data_bytes"),), {"x": 1}, arrays))
    out = unpack(data)
    assert out.key == "k" and out.files == (Dependency("/a/b.csv", "data_bytes"),)
    for a, b in zip(arrays, out.arrays):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    with pytest.raises(BadEntry):
        unpack(data[:-1])
    files = (Dependency("/a/b.csv", "data_bytes"), Dependency("/a/c.yaml", "spec_bytes"))
    key = entry_key("spec", files, ["0" * 64, "1" * 64])
    assert key != entry_key("spec", files, ["0" * 64, "2" * 64])  # another byte in a file
    assert key != entry_key("other spec", files, ["0" * 64, "1" * 64])
    assert key != entry_key("spec", (files[0], Dependency("/a/link.yaml", "spec_bytes")), ["0" * 64, "1" * 64])


def test_what_the_codec_cannot_write_is_not_cached(folder):
    program = bprog.load(SPECS / "examples" / "sprinkler.yaml", cache=False)
    odd = program.replace_terms({0: Table(program.terms[0].scope, program.terms[0].probs.astype(object))})
    with pytest.raises(Uncacheable, match="object"):
        Codec(cacheable()).encode(odd)


# -- where, when, how much -------------------------------------------------------
def test_the_cache_folder_follows_the_environment(tmp_path):
    assert default_folder({"BPROG_CACHE_DIR": "/x/y", "XDG_CACHE_HOME": "/z"}) == Path("/x/y")
    assert default_folder({"XDG_CACHE_HOME": "/z"}) == Path("/z/bprog")
    assert ProgramCache.from_environment(environ={"BPROG_CACHE": "0"}) is None
    assert ProgramCache.from_environment(environ={"BPROG_CACHE_DIR": str(tmp_path)}).folder == tmp_path


def test_bprog_cache_0_turns_it_off(folder, monkeypatch):
    monkeypatch.setenv("BPROG_CACHE", "0")
    bprog.load(SPECS / "examples" / "dice.yaml")
    assert entries(folder) == []


def test_the_cli_uses_the_cache_unless_told_not_to(folder, capsys, no_build):
    spec = str(SPECS / "examples" / "sprinkler.yaml")
    status, uncached, _ = run_cli(capsys, "ask", spec, "P(Rain | Wet=wet)", "--no-cache")
    assert status == 0 and entries(folder) == []
    assert run_cli(capsys, "ask", spec, "P(Rain | Wet=wet)")[0] == 0
    assert len(entries(folder)) == 1
    no_build()
    status, cached, _ = run_cli(capsys, "ask", spec, "P(Rain | Wet=wet)")
    assert status == 0 and cached == uncached


def test_the_repl_uses_the_cache_unless_told_not_to(folder, capsys):
    """--no-cache holds for the specs on the command line and for those a ``load`` line reads."""
    spec, other = (str(SPECS / "examples" / name) for name in ("sprinkler.yaml", "dice.yaml"))
    script = f"P(Rain | Wet=wet)\nload {other}\n"
    status, out, _ = run_cli(capsys, "repl", spec, "--no-cache", "--allow-path", str(SPECS), stdin=script)
    assert status == 0 and "0.708" in out and entries(folder) == []
    status, cached, _ = run_cli(capsys, "repl", spec, "--allow-path", str(SPECS), stdin=script)
    assert status == 0 and cached == out and len(entries(folder)) == 2


def test_prune_removes_old_entries_then_the_least_recently_used(tmp_path):
    """Of bprog's own files (named by a key, starting with the entries' header); a file of the same name
    pattern without the header, and any other file, stay."""
    now = time.time()

    def aged(name: str, data: bytes, days: float) -> str:
        (tmp_path / name).write_bytes(data)
        os.utime(tmp_path / name, (now - days * 86400, now - days * 86400))
        return name

    names = [aged(f"{i:064x}{SUFFIX}", MAGIC + b"x" * 86, days) for i, days in enumerate([40, 3, 2, 1])]
    dead = aged(f".{'a' * 64}{SUFFIX}.0badf00d.tmp", MAGIC[:5], 2 / 24)
    kept = [aged(f"{'b' * 64}{SUFFIX}", b"not an entry" * 9, 40), aged(f".{'c' * 64}{SUFFIX}.1.tmp", b"mine", 1),
            aged("thesis.bpc", MAGIC, 40), aged("report.tmp", b"", 1)]
    removed = prune(tmp_path, max_bytes=250, max_age=30 * 86400, now=now)
    assert sorted(p.name for p in removed) == sorted([dead, names[0], names[1]])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names[2:] + kept)


def test_a_hit_refreshes_the_entry_so_it_is_pruned_last(folder):
    path = SPECS / "examples" / "dice.yaml"
    bprog.load(path)
    [entry] = entries(folder)
    os.utime(entry, (0, 0))
    bprog.load(path)
    assert entry.stat().st_mtime > time.time() - 3600


# -- what a one-shot command imports ---------------------------------------------
def run_python(code: str, folder: Path) -> str:
    import subprocess
    import sys

    env = {**os.environ, "BPROG_CACHE_DIR": str(folder)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


# What a cached `bprog ask` on a program of tables never imports: libraries it does not use, bprog's layers above
# reading (maps, REPL, executors, learning), the spec reader and what only reading needs (the YAML nodes, a form's
# parameter readers, the expression language), the other commands, the form families it does not hold, sampling,
# binding, the executor and the row programs (a question asked once answers from the tables, bprog.engine.once);
# and from the standard library, hashlib (OpenSSL's start), secrets, difflib, traceback (only under --debug), html
# (its entity table), shutil (argparse's terminal size, with bz2 and lzma) and the editable install's import hook.
NOT_ON_THE_CACHED_ASK = (
    "scipy", "networkx", "yaml", "multiprocessing", "hashlib", "_hashlib", "secrets", "difflib", "traceback", "html",
    "shutil", "bz2", "lzma",
    "bprog.maps", "bprog.repl", "bprog.scale.executors", "bprog.learn", "bprog.data",
    "bprog.spec", "bprog.formkeys", "bprog.timeslice", "bprog.indexing", "bprog.yamlsrc", "bprog.forms.params",
    "bprog.forms.exprparams", "bprog.forms.expr",
    "bprog.commands.check", "bprog.commands.compare", "bprog.commands.convert", "bprog.commands.draw",
    "bprog.commands.learn", "bprog.commands.map", "bprog.commands.repl", "bprog.plot", "bprog.interop",
    "bprog.forms.uniform", "bprog.forms.gaussian", "bprog.forms.deterministic", "bprog.forms.question",
    "bprog.engine.ancestral", "bprog.engine.bind", "bprog.engine.rows", "bprog.engine.execute", "bprog.engine.labels",
    "bprog.engine.backward",
)

ASK_AND_LIST = f"""
import sys, bprog.cli
status = bprog.cli.main(["ask", "specs/examples/sprinkler.yaml", "P(Rain | Wet=wet)"])
heavy = sorted(m for m in sys.modules if m.startswith("__editable__") or any(
    m == name or m.startswith(name + ".") for name in {NOT_ON_THE_CACHED_ASK!r}))
print(status, heavy)
"""


def test_a_plain_ask_on_a_cached_spec_imports_neither_scipy_nor_networkx(folder):
    """Nor PyYAML, the maps, the REPL, the executors, the learners, the reader, the other commands...: the program
    comes from the cache, and the answer is the program's."""
    run_python(ASK_AND_LIST, folder)  # builds the entry (the cycle check imports networkx then)
    out = run_python(ASK_AND_LIST, folder).splitlines()
    assert out[-1] == "0 []"
    assert out[0].split() == ["Rain", "P"] and out[1].split()[:2] == ["no", "0.292"]


def test_the_classes_a_cache_entry_may_name_later_are_the_ones_it_imports():
    """api.LATER_CLASSES (names in the cache key, imported when an entry names one) are exactly the classes
    api._later_classes imports, and each is found under its name."""
    from bprog import api

    later = api._later_classes()
    assert sorted(f"{c.__module__}.{c.__qualname__}" for c in later) == sorted(api.LATER_CLASSES)
    classes = cacheable()
    assert set(api.LATER_CLASSES) <= set(classes.names())
    assert all(classes.get(f"{c.__module__}.{c.__qualname__}") is c for c in later)
    assert classes.get("os.system") is None


@pytest.mark.parametrize("size", [0, 3, SMALL_DIGEST, SMALL_DIGEST + 1])
def test_a_digest_is_the_sha256_of_the_bytes_whichever_implementation(size):
    import hashlib

    data = bytes(range(256)) * (size // 256) + bytes(size % 256)
    assert bytes_digest(data) == hashlib.sha256(data).hexdigest()
    assert bytes_digest(memoryview(data)) == hashlib.sha256(data).hexdigest()
    assert text_digest("é" * size) == hashlib.sha256(("é" * size).encode("utf-8")).hexdigest()


def test_import_bprog_alone_imports_nothing_of_bprog_and_learn_is_the_function(folder):
    out = run_python(
        "import sys, bprog\n"
        "print(sorted(m for m in sys.modules if m.startswith('bprog')))\n"
        "from bprog.learn import Unlearned  # the subpackage first: bprog.learn must stay the function\n"
        "import bprog.learn.table\n"
        "program = bprog.read_spec('variables: {A: [a, b]}\\ndecomposition: [P(A)]\\n'\n"
        "                          'forms: {P(A): {learn: {form: table, prior: none}}}\\n')\n"
        "print(callable(bprog.learn), bprog.learn(program, {'A': ['a', 'b', 'b', 'b']}).ask('P(A)').probs.tolist())\n",
        folder).splitlines()
    assert out == ["['bprog']", "True [0.25, 0.75]"]


def test_a_fifo_in_place_of_an_entry_is_not_waited_on(folder):
    path = SPECS / "examples" / "dice.yaml"
    bprog.load(path)
    [entry] = entries(folder)
    entry.unlink()
    os.mkfifo(entry)
    same(bprog.load(path, cache=False), bprog.load(path))  # built again, not blocked on the FIFO
