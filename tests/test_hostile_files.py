"""Hostile file references: no leaks (class 1), no hangs (class 3), located errors (class 4), atomic writes (class 7).

A spec may name files in its own folder and below; ``..``, absolute paths and
links leading out are refused unless allowed (--allow-path, allow_paths=); only
regular files are opened; results are written atomically. See docs/security.md.
"""

from __future__ import annotations

import errno
import json
import os
import resource
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.errors import MESSAGE_CHARS, FileError
from bprog.files import FilePolicy, atomic_write

from conftest import ROOT, run_cli
from sandbox import run_limited

SECRET = "SECRET-a2f9c1"  # written into files outside the spec's folder: must never be printed
TABLE_SPEC = """\
variables:
  A: [x, y]
decomposition: [P(A)]
forms:
  P(A): {learn: {form: table, data: DATA}}
"""
OTHER = """\
variables:
  A: [x, y]
  B: [x, y]
decomposition: [P(A), P(B | A)]
forms:
  P(A): {table: [0.5, 0.5]}
  P(B | A): {table: {x: [0.9, 0.1], y: [0.2, 0.8]}}
"""
QUESTION_SPEC = """\
variables:
  A: [x, y]
  B: [x, y]
decomposition: [P(A), P(B | A)]
forms:
  P(A): uniform
  P(B | A): {question: {spec: SPEC, ask: "P(B | A)"}}
"""
MAP = OTHER + """\
  # roles
map: {perception: [B], location: [A], next: [A_next], action: [R]}
"""


@pytest.fixture
def layout(tmp_path):
    """``home/`` holds secrets (a CSV whose cells are the secret, a spec, a text); ``spec/`` holds the specs."""
    home, folder = tmp_path / "home", tmp_path / "spec"
    home.mkdir()
    folder.mkdir()
    (home / "data.csv").write_text(f"A\nx\nx\ny\n{SECRET}\n")
    (home / "other.yaml").write_text(OTHER.replace("program", "p") + f"# {SECRET}\n")
    (home / "notes.txt").write_text(f"{SECRET}: the password\n")
    (folder / "out").symlink_to(home)  # a link inside the folder that leads out
    return tmp_path


def refused(status: int, out: str, err: str, spec: Path, line: int) -> str:
    """The one-line refusal located at ``spec:line``, with no secret in it."""
    assert status == 2, err
    assert SECRET not in out + err
    assert err.count("\n") == 1 and err.startswith(f"bprog: {spec}:{line}: "), err
    return err


def home_references(root: Path, name: str) -> list[str]:
    """Ways a spec in root/spec can name root/home/NAME: up, absolute, through a link, up from below."""
    return [f"../home/{name}", str(root / "home" / name), f"out/{name}", f"./sub/../../home/{name}"]


@pytest.mark.parametrize("way", range(4))
def test_learn_data_outside_the_folder_is_refused_and_never_quoted(layout, capsys, way):
    spec = layout / "spec" / "s.yaml"
    reference = home_references(layout, "data.csv")[way]
    spec.write_text(TABLE_SPEC.replace("DATA", reference))
    err = refused(*run_cli(capsys, "check", str(spec)), spec, 5)
    linked = f" (it leads to {layout / 'home' / 'data.csv'})" if way == 2 else ""
    assert err.endswith(f"learn P(A): data: {reference} is outside the spec's folder{linked}; a spec may name files "
                        "in its folder and below, and in folders allowed with --allow-path DIR (bprog.load(..., "
                        "allow_paths=[DIR]))\n"), err


@pytest.mark.parametrize("way", range(4))
def test_question_spec_outside_the_folder_is_refused(layout, capsys, way):
    spec = layout / "spec" / "s.yaml"
    spec.write_text(QUESTION_SPEC.replace("SPEC", home_references(layout, "other.yaml")[way]))
    err = refused(*run_cli(capsys, "ask", str(spec), "P(B)"), spec, 7)
    assert "is outside the spec's folder" in err


def test_compose_parts_and_prediction_data_outside_the_folder_are_refused(layout, capsys):
    maps = ROOT / "specs" / "examples" / "maps"
    spec = layout / "spec" / "both.yaml"
    spec.write_text(f"compose:\n  superposition: [{maps / 'obstacle.yaml'}, {maps / 'light.yaml'}]\n")
    refused(*run_cli(capsys, "check", str(spec)), spec, 2)
    spec.write_text((maps / "places.yaml").read_text().replace("transitions.csv", "../home/data.csv"))
    for name in ("obstacle.yaml", "wall.yaml"):  # the sub-maps themselves are allowed: copy them in
        (layout / "spec" / name).write_text((maps / name).read_text())
    status, out, err = run_cli(capsys, "check", str(spec))
    assert status == 2 and SECRET not in out + err
    assert "../home/data.csv is outside the spec's folder" in err, err


def test_allowed_folders_are_read_from_the_cli_the_repl_and_python(layout, capsys):
    spec = layout / "spec" / "s.yaml"
    spec.write_text(TABLE_SPEC.replace("DATA", "../home/good.csv"))
    (layout / "home" / "good.csv").write_text("A\nx\nx\ny\n")
    expected = [(2 + 1) / (3 + 2), (1 + 1) / (3 + 2)]  # Laplace's rule on x, x, y
    program = bprog.load(spec, allow_paths=[layout / "home"])
    assert np.allclose(program.ask("P(A)").probs, expected)
    status, out, err = run_cli(capsys, "ask", str(spec), "P(A)", "--json", "--allow-path", str(layout / "home"))
    assert status == 0, err
    assert [row["p"] for row in json.loads(out)["rows"]] == pytest.approx(expected)
    status, out, err = run_cli(capsys, "repl", str(spec), "--allow-path", str(layout / "home"), "--json",
                               stdin="P(A)\n")
    assert status == 0, err
    assert [row["p"] for row in json.loads(out)["rows"]] == pytest.approx(expected)
    with pytest.raises(FileError, match="is outside the spec's folder"):
        bprog.load(spec)  # and without the option, refused


def test_a_repl_script_cannot_load_files_from_elsewhere(layout, capsys, monkeypatch):
    monkeypatch.chdir(layout / "spec")
    script = "load ../home/other.yaml\nvars\n"
    status, out, err = run_cli(capsys, "repl", stdin=script)
    assert status == 1 and SECRET not in out + err
    assert err.splitlines() == [
        "error: load: ../home/other.yaml is outside the working folder; the REPL loads files in it, in the folders of "
        "the specs given to it, and in folders allowed with --allow-path DIR",
        "error: no program loaded; use: load FILE [as NAME]"]
    status, out, err = run_cli(capsys, "repl", "--allow-path", str(layout / "home"), stdin=script)
    assert (status, err) == (0, "") and out.startswith("loaded other: 2 variables, 2 terms\n")
    (layout / "spec" / "mine.yaml").write_text(OTHER)
    status, out, err = run_cli(capsys, "repl", stdin="load mine.yaml\nload out/other.yaml\n")
    assert status == 1 and out == "loaded mine: 2 variables, 2 terms\n" and "out/other.yaml is outside" in err


def test_a_link_out_of_an_allowed_folder_is_still_refused(layout):
    allowed = layout / "allowed"
    allowed.mkdir()
    (allowed / "data.csv").symlink_to(layout / "home" / "data.csv")
    spec = layout / "spec" / "s.yaml"
    spec.write_text(TABLE_SPEC.replace("DATA", str(allowed / "data.csv")))
    with pytest.raises(FileError, match=r"leads to .*home/data.csv"):
        bprog.load(spec, allow_paths=[allowed])


def test_kernel_files_are_never_read_even_when_allowed(layout, capsys, monkeypatch):
    monkeypatch.setenv("BPROG_TEST_SECRET", SECRET)  # /proc/self/environ would show it
    spec = layout / "spec" / "s.yaml"
    spec.write_text(TABLE_SPEC.replace("DATA", "/proc/self/environ"))
    err = refused(*run_cli(capsys, "check", str(spec), "--allow-path", "/"), spec, 5)
    assert f"not a regular file on disk (it is /proc/{os.getpid()}/environ, under /proc: the kernel's state)" in err
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    status, out, err = run_cli(capsys, "learn", str(spec), "--data", "/proc/self/environ")
    assert status == 2 and SECRET not in out + err
    assert err == (f"bprog: /proc/self/environ: not a regular file on disk (it is /proc/{os.getpid()}/environ, under "
                   "/proc: the kernel's state); only regular files are read\n")


@pytest.mark.skipif(not os.access("/etc/shadow", os.R_OK), reason="needs a readable /etc/shadow (run as root)")
def test_as_root_no_reference_prints_etc_shadow(layout, capsys):
    users = [line.split(":")[0] + ":" for line in Path("/etc/shadow").read_text().splitlines() if ":" in line]
    spec = layout / "spec" / "s.yaml"
    for text in (TABLE_SPEC.replace("DATA", "/etc/shadow"), QUESTION_SPEC.replace("SPEC", "/etc/shadow")):
        spec.write_text(text)
        for extra in ((), ("--allow-path", "/etc")):  # even allowed, it is read but not echoed
            status, out, err = run_cli(capsys, "ask", str(spec), "P(A)", *extra)
            assert status == 2 and err.count("\n") == 1, err
            assert not [user for user in users if user in err], err
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    status, out, err = run_cli(capsys, "learn", str(spec), "--data", "/etc/shadow")
    assert status == 2 and not [user for user in users if user in err], err
    assert "missing column 'A' (needed by P(A)); columns: <" in err


def test_a_header_that_is_not_names_is_not_echoed(tmp_path, capsys):
    spec, data = tmp_path / "s.yaml", tmp_path / "env.csv"
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    data.write_text("HOME=/root,TOKEN=ghp_0123456789abcdef,Dir\n1,2,3\n")
    status, _, err = run_cli(capsys, "learn", str(spec), "--data", str(data))
    assert (status, err) == (2, f"bprog: {data}: missing column 'A' (needed by P(A)); columns: <10 characters>, "
                                "<26 characters>, Dir\n")


def test_a_foreign_file_in_the_folder_is_not_echoed(layout, capsys):
    folder = layout / "spec"
    long_line = "PASSWORD=" + "hunter2" * 120  # a YAML key is at most 1024 characters
    (folder / "notes.csv").write_text(long_line + "\nmore\n")
    (folder / "notes.yaml").write_text(f"{long_line}: 1\n")
    spec = folder / "s.yaml"
    for text, needle in ((TABLE_SPEC.replace("DATA", "notes.csv"), "missing column 'A' (needed by P(A)); columns: "
                                                                  "<849 characters>"),
                         (QUESTION_SPEC.replace("SPEC", "notes.yaml"),
                          "unknown top-level key <849 characters>; valid:")):
        spec.write_text(text)
        status, out, err = run_cli(capsys, "check", str(spec))
        assert status == 2 and needle in err, err
        assert "hunter2" not in err
        assert len(err) <= MESSAGE_CHARS + len(f"bprog: {spec}:7: \n")


# -- only regular files: FIFOs, devices and stdin would block or never end (class 3) ----------------------
@pytest.mark.parametrize("command", ["learn-data", "spec-data", "question-spec", "compose-part", "top-spec"])
def test_fifos_are_refused_without_blocking(tmp_path, command):
    for name in ("pipe.csv", "pipe.yaml"):
        os.mkfifo(tmp_path / name)
    spec = tmp_path / "s.yaml"
    spec.write_text({"spec-data": TABLE_SPEC.replace("DATA", "pipe.csv"),
                     "question-spec": QUESTION_SPEC.replace("SPEC", "pipe.yaml"),
                     "compose-part": "compose:\n  superposition: [pipe.yaml, pipe.yaml]\n"}.get(
                         command, TABLE_SPEC.replace(", data: DATA", "")))
    argv = {"learn-data": ["learn", str(spec), "--data", str(tmp_path / "pipe.csv")],
            "top-spec": ["check", str(tmp_path / "pipe.yaml")]}.get(command, ["check", str(spec)])
    run = run_limited(argv, tmp_path)  # in a child: if it blocked, only the child would hang (and be killed)
    assert run.status == 2, run.err
    assert run.err.count("\n") == 1
    assert ": not a regular file (a FIFO); only regular files are read" in run.err
    assert run.err.startswith("bprog: " + (str(tmp_path / "pipe") if command in ("learn-data", "top-spec")
                                           else f"{spec}:")), run.err


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/stdin", "/dev/null", "/dev/urandom"])
def test_devices_are_refused(tmp_path, device):
    spec = tmp_path / "s.yaml"
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    run = run_limited(["learn", str(spec), "--data", device], tmp_path, stdin="A\nx\n")
    assert run.status == 2, run.err
    assert run.err.startswith(f"bprog: {device}: ") and "only regular files are read" in run.err


# -- located errors instead of tracebacks (class 4) -----------------------------------------------------
def test_symlink_loops_are_located(tmp_path, capsys):
    for suffix in ("csv", "yaml"):
        (tmp_path / f"a.{suffix}").symlink_to(tmp_path / f"b.{suffix}")
        (tmp_path / f"b.{suffix}").symlink_to(tmp_path / f"a.{suffix}")
    spec = tmp_path / "s.yaml"
    for text, name in ((TABLE_SPEC.replace("DATA", "a.csv"), "a.csv"),
                       (QUESTION_SPEC.replace("SPEC", "a.yaml"), "a.yaml")):
        spec.write_text(text)
        status, _, err = run_cli(capsys, "check", str(spec))
        assert status == 2 and f"{name}: a loop of symbolic links" in err and err.startswith(f"bprog: {spec}:"), err
    status, _, err = run_cli(capsys, "check", str(tmp_path / "a.csv"))
    assert (status, err) == (2, f"bprog: {tmp_path / 'a.csv'}: unknown file type '.csv'; valid: .yaml, .yml, .bif, "
                                 ".bifxml, .dsl, .gz, .net, .uai, .xdsl, .xmlbif\n")
    (tmp_path / "c.yaml").symlink_to(tmp_path / "c.yaml")
    status, _, err = run_cli(capsys, "check", str(tmp_path / "c.yaml"))
    assert (status, err) == (2, f"bprog: {tmp_path / 'c.yaml'}: a loop of symbolic links\n")


@pytest.mark.parametrize("value, expression, message", [
    (".inf", "round(A)", "A=inf: cannot convert float infinity to integer in 'round(A)'"),
    ("1", "round(A * 1e308 * 10 - A * 1e308 * 10)", "A=1: cannot convert float NaN to integer in 'round(A * 1e308 * "),
])
def test_round_of_infinity_or_nan_is_located(write_spec, capsys, value, expression, message):
    spec = write_spec(f"variables:\n  A: {{values: [0, {value}]}}\n  B: [0, 1]\n"
                      "decomposition: [P(A), P(B | A)]\nforms:\n  P(A): uniform\n"
                      f"  P(B | A): {{deterministic: \"{expression}\"}}\n")
    status, _, err = run_cli(capsys, "check", str(spec))
    assert status == 2 and err.startswith(f"bprog: {spec}:7: deterministic P(B | A) at {message}"), err


def test_out_that_is_a_folder_or_in_a_missing_folder_is_located(tmp_path, capsys):
    spec, data = tmp_path / "s.yaml", tmp_path / "d.csv"
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    data.write_text("A\nx\n")
    status, _, err = run_cli(capsys, "learn", str(spec), "--data", str(data), "--out", str(tmp_path))
    assert (status, err) == (2, f"bprog: {tmp_path}: is a folder; give the name of a file to write\n")
    missing = tmp_path / "no" / "out.yaml"
    status, _, err = run_cli(capsys, "learn", str(spec), "--data", str(data), "--out", str(missing))
    assert (status, err) == (2, f"bprog: {missing}: cannot write: the folder {missing.parent} does not exist\n")
    status, _, err = run_cli(capsys, "convert", str(spec), "--out", str(tmp_path))
    assert (status, err) == (2, f"bprog: {tmp_path}: is a folder; give the name of a file to write\n")


def test_a_full_disk_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "learned.yaml"
    target.write_text("the old spec\n")

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    with pytest.raises(FileError, match=r"learned.yaml: cannot write: No space left on device \(the old file, "
                                        r"if any, is unchanged\)"):
        atomic_write(target, "the new spec\n" * 1000)
    monkeypatch.undo()
    assert target.read_text() == "the old spec\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["learned.yaml"]


def test_an_internal_error_is_one_line_asking_for_a_bug_report(monkeypatch, capsys):
    import bprog.commands.check as check

    monkeypatch.setattr(check, "load_any", lambda *a, **k: {}["boom"])
    spec = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
    status, out, err = run_cli(capsys, "check", spec)
    assert (status, out) == (70, "")
    assert err == ("bprog: internal error (KeyError: 'boom'); this is a bug in bprog; please report it with the "
                   "command that caused it (--debug shows the traceback)\n")
    status, _, err = run_cli(capsys, "check", spec, "--debug")
    assert status == 70 and err.startswith("Traceback (most recent call last):") and "KeyError: 'boom'" in err
    assert err.splitlines()[-1].startswith("bprog: internal error (KeyError: 'boom')")


def test_the_repl_ends_on_an_internal_error_with_one_line(monkeypatch, capsys):
    import bprog.repl.builtin as builtin

    monkeypatch.setattr(builtin, "variables_text", lambda *a: 1 / 0)
    status, out, err = run_cli(capsys, "repl", str(ROOT / "specs" / "examples" / "sprinkler.yaml"),
                               stdin="vars\nP(Rain)\n")
    assert (status, out) == (70, "")
    assert err.startswith("bprog: internal error (ZeroDivisionError: division by zero); this is a bug in bprog")


# -- atomic writes (class 7) -----------------------------------------------------------------------------
def test_learn_out_cut_short_by_a_file_size_limit_leaves_the_old_spec(tmp_path):
    spec, data, out = tmp_path / "s.yaml", tmp_path / "d.csv", tmp_path / "learned.yaml"
    spec.write_text(TABLE_SPEC.replace(", data: DATA", ""))
    data.write_text("A\nx\ny\n")
    out.write_text("# the spec learned yesterday\n")

    def small_files():  # every file the child writes is cut at 100 bytes (the learned spec is longer)
        resource.setrlimit(resource.RLIMIT_FSIZE, (100, 100))

    done = subprocess.run([sys.executable, "-m", "bprog.cli", "learn", str(spec), "--data", str(data),
                           "--out", str(out)], capture_output=True, text=True, preexec_fn=small_files, timeout=60)
    assert done.returncode == 2, done.stderr
    assert done.stderr == f"bprog: {out}: cannot write: File too large (the old file, if any, is unchanged)\n"
    assert out.read_text() == "# the spec learned yesterday\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv", "learned.yaml", "s.yaml"]
    done = subprocess.run([sys.executable, "-m", "bprog.cli", "learn", str(spec), "--data", str(data),
                           "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert np.allclose(bprog.load(out).ask("P(A)").probs, [0.5, 0.5])


def test_atomic_write_replaces_whole_and_keeps_the_permissions(tmp_path):
    target = tmp_path / "r.txt"
    atomic_write(target, "one\n")
    assert target.read_text() == "one\n"
    os.chmod(target, 0o640)
    atomic_write(target, b"two\n")
    assert target.read_bytes() == b"two\n"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["r.txt"]


def test_program_save_is_atomic(tmp_path, monkeypatch):
    program = bprog.load(ROOT / "specs" / "examples" / "sprinkler.yaml")
    target = tmp_path / "copy.yaml"
    target.write_text("old\n")
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError(errno.EIO, "Input/output error")))
    with pytest.raises(FileError, match="copy.yaml: cannot write: Input/output error"):
        program.save(target)
    monkeypatch.undo()
    assert target.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["copy.yaml"]
    program.save(target)
    assert np.allclose(bprog.load(target).ask("P(Rain | Wet=wet)").probs, program.ask("P(Rain | Wet=wet)").probs)


def test_koala_behaviours_follow_the_policy(tmp_path):
    from koala.behaviours.spec import SHIPPED_SPECS, load_behaviour

    text = (SHIPPED_SPECS / "behaviours" / "obstacle_avoidance.yaml").read_text()
    elsewhere = tmp_path / "maps"
    elsewhere.mkdir()
    (elsewhere / "map.yaml").write_text((SHIPPED_SPECS / "proximity_map.yaml").read_text())
    (tmp_path / "mine").mkdir()
    path = tmp_path / "mine" / "b.yaml"
    path.write_text(text.replace("../proximity_map.yaml", "../maps/map.yaml"))
    with pytest.raises(FileError, match=r"b.yaml:3: map: ../maps/map.yaml is outside the spec's folder"):
        load_behaviour(path)
    assert load_behaviour(path, allow_paths=(elsewhere,)).map_path == (elsewhere / "map.yaml").resolve()
    path.write_text(text.replace("../proximity_map.yaml", str(SHIPPED_SPECS / "proximity_map.yaml")))
    assert load_behaviour(path).load_map().name == "koala_proximity_map"  # koala's own maps are always allowed


def test_the_policy_object_alone():
    policy = FilePolicy.make(["/tmp/../tmp"]).rooted("/srv/specs")
    assert policy.root == Path(os.path.realpath("/srv/specs")) and policy.allow == (Path(os.path.realpath("/tmp")),)
    assert policy.rooted("/elsewhere") is policy  # the first spec loaded sets the root; nested ones keep it
    assert policy.reference("a/b.csv", "/srv/specs/sub", "s.yaml", 3) == Path("/srv/specs/sub/a/b.csv")
    with pytest.raises(FileError, match=r"^s.yaml:3: data: ../../x is outside the spec's folder"):
        policy.reference("../../x", "/srv/specs/sub", "s.yaml", 3, "data")
    with pytest.raises(FileError, match=r"^s.yaml:4: data: '' is not a file name"):
        policy.reference("", "/srv/specs", "s.yaml", 4, "data")
