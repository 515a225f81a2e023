"""Hostile output targets (issue 24, item 1): one writer decides by what the target is.

A regular file or a new name is written atomically; a character device, a FIFO
or a link to one (``/dev/null``, ``/dev/stdout``, ``/proc/self/fd/N``) is
written in place and never replaced; a folder, an empty name, a missing folder,
a path under a regular file, a file under ``/proc``, an unwritable folder or a
full disk is one located line, exit 2, and no temporary file. See
docs/security.md, "Outputs".
"""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.errors import FileError
from bprog.outputs import atomic_write, open_stream, output_target

from conftest import ROOT, run_cli

SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
QUESTION = "P(Cloudy | Rain)"
ANSWERS = "Cloudy=no,Cloudy=yes\n0.2,0.7999999999999999\n0.7999999999999999,0.2\n"  # P(Cloudy | Rain=yes), =no
LEARN = "variables:\n  A: [x, y]\ndecomposition: [P(A)]\nforms:\n  P(A): {learn: {form: table}}\n"


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A folder with evidence, a spec to learn and its data; the working folder."""
    (tmp_path / "ev.csv").write_text("Rain\nyes\nno\n")
    (tmp_path / "learn.yaml").write_text(LEARN)
    (tmp_path / "data.csv").write_text("A\nx\nx\ny\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def null_copy(path: Path) -> Path:
    """A character device node with /dev/null's numbers (1, 3), made as the tests run as root."""
    os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    return path


WRITERS = {  # each command that writes a result, with the target last
    "ask --batch --out": ("ask", SPRINKLER, QUESTION, "--batch", "ev.csv", "--out"),
    "learn --out": ("learn", "learn.yaml", "--data", "data.csv", "--out"),
    "convert --out": ("convert", SPRINKLER, "--out"),
}


@pytest.mark.parametrize("command", sorted(WRITERS))
def test_a_copy_of_dev_null_stays_a_device(work, capsys, command):
    device = null_copy(work / "null")
    status, _, err = run_cli(capsys, *WRITERS[command], str(device))
    assert status == 0 and "bprog:" not in err, err
    info = os.lstat(device)
    assert stat.S_ISCHR(info.st_mode) and os.major(info.st_rdev) == 1 and os.minor(info.st_rdev) == 3
    assert sorted(p.name for p in work.iterdir()) == ["data.csv", "ev.csv", "learn.yaml", "null"]


def test_draw_and_the_repl_write_into_a_device_named_like_a_picture(work, capsys):
    device = null_copy(work / "graph.svg")
    status, out, _ = run_cli(capsys, "draw", SPRINKLER, "-o", str(device))
    assert status == 0 and out.startswith(f"wrote {device}: 4 variables")
    status, out, err = run_cli(capsys, "repl", SPRINKLER, stdin="draw-graph graph.svg\n")
    assert (status, err) == (0, "") and "wrote graph.svg: the graph of" in out
    assert stat.S_ISCHR(os.lstat(device).st_mode)


def test_a_link_to_this_process_s_open_file_gets_the_bytes_and_stays_a_link(work, capsys):
    read_end, write_end = os.pipe()
    link = work / "answers.csv"
    link.symlink_to(f"/proc/self/fd/{write_end}")
    try:
        status, _, err = run_cli(capsys, *WRITERS["ask --batch --out"], str(link))
        os.close(write_end)
        with os.fdopen(read_end, "rb") as pipe:
            got = pipe.read()
    finally:
        for fd in (read_end, write_end):
            try:
                os.close(fd)
            except OSError:
                pass
    assert (status, got.decode()) == (0, ANSWERS), err
    assert link.is_symlink() and os.readlink(link) == f"/proc/self/fd/{write_end}"


def test_dev_stdout_redirected_to_a_file_keeps_the_order_of_what_was_printed(work):
    """The shell's file stays the shell's: the answers, then the command's own line, nothing overwritten."""
    with open(work / "shell.txt", "wb") as redirected:
        done = subprocess.run([sys.executable, "-m", "bprog.cli", *WRITERS["ask --batch --out"], "/dev/stdout",
                               "--quiet"], stdout=redirected, stderr=subprocess.PIPE, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert (work / "shell.txt").read_text() == ANSWERS + "answered 2 rows -> /dev/stdout\n"


def test_a_fifo_with_a_reader_gets_the_same_bytes_as_a_file(work, capsys):
    fifo = work / "answers.fifo"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    status, _, err = run_cli(capsys, *WRITERS["ask --batch --out"], str(fifo))
    reader.join(timeout=30)
    assert (status, received) == (0, [ANSWERS.encode()]), err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    status, _, _ = run_cli(capsys, *WRITERS["ask --batch --out"], "plain.csv")
    assert status == 0 and (work / "plain.csv").read_bytes() == received[0]


def test_a_link_to_a_regular_file_is_followed_never_replaced(work, capsys):
    (work / "real.yaml").write_text("# old\n")
    (work / "link.yaml").symlink_to("real.yaml")
    status, _, err = run_cli(capsys, *WRITERS["learn --out"], "link.yaml")
    assert status == 0, err
    assert (work / "link.yaml").is_symlink() and os.readlink(work / "link.yaml") == "real.yaml"
    assert np.allclose(bprog.load(work / "real.yaml").ask("P(A)").probs, [(2 + 1) / (3 + 2), (1 + 1) / (3 + 2)])  # laplace


def refusals(work: Path) -> dict[str, tuple[str, str]]:
    """Targets that may not be written: target -> the one line said about it (after ``bprog: ``)."""
    (work / "plain").write_text("a regular file\n")
    return {
        "": ("", "'' is not a file name; give the name of a file to write"),
        "folder": (str(work), "is a folder; give the name of a file to write"),
        "missing folder": ("nowhere/out.csv", "cannot write: the folder nowhere does not exist"),
        "under a file": ("plain/out.csv", "cannot write: plain is not a folder"),
        "/proc/self/x.csv": ("/proc/self/x.csv", "cannot write: it is under /proc (the kernel's state); "
                                                 "give the name of a file on disk"),
        "/proc/sys": ("/proc/sys/vm/drop_caches", "cannot write: it is under /proc (the kernel's state); "
                                                  "give the name of a file on disk"),
        "a mistyped device": ("/dev/nul", "cannot write: /dev holds devices, and it has no nul"),
    }


@pytest.mark.parametrize("command", sorted(WRITERS) + ["draw -o"])
def test_targets_that_may_not_be_written_are_one_line_before_any_work(work, capsys, command):
    for case, (target, says) in refusals(work).items():
        before = sorted(p.name for p in work.iterdir())
        if command == "draw -o":  # a picture's name ends in .svg; the spec does not exist: the output comes first
            target = target + ".svg" if case not in ("", "folder") else target
            argv = ("draw", "no-such-spec.yaml", "-o", target)
        else:
            argv = (*WRITERS[command][:1], "no-such-spec.yaml", *WRITERS[command][2:], target)
        status, out, err = run_cli(capsys, *argv)
        shown = says.replace("nul", "nul.svg") if command == "draw -o" else says
        assert status == 2 and out == "" and err.count("\n") == 1, (case, err)
        assert err.startswith("bprog: ") and shown in err and (target == "" or target in err), (case, err)
        assert sorted(p.name for p in work.iterdir()) == before, case
    assert not Path("/dev/nul").exists() and not Path("/dev/nul.svg").exists()


def test_an_unwritable_folder_is_one_line_and_no_temporary(work, capsys, monkeypatch):
    real_open = os.open

    def refusing(path, flags, *args, **kwargs):  # root ignores permission bits: the kernel's answer, simulated
        if flags & os.O_CREAT:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", refusing)
    status, _, err = run_cli(capsys, *WRITERS["ask --batch --out"], "answers.csv")
    monkeypatch.undo()
    assert (status, err) == (2, f"bprog: answers.csv: cannot write in {work}: Permission denied\n")
    assert sorted(p.name for p in work.iterdir()) == ["data.csv", "ev.csv", "learn.yaml"]


def test_a_full_disk_while_streaming_answers_leaves_the_old_file_and_no_temporary(work, capsys, monkeypatch):
    (work / "answers.csv").write_text("yesterday's answers\n")

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    status, _, err = run_cli(capsys, *WRITERS["ask --batch --out"], "answers.csv")
    monkeypatch.undo()
    assert (status, err) == (2, "bprog: answers.csv: cannot write: No space left on device (the old file, if any, "
                                "is unchanged)\n")
    assert (work / "answers.csv").read_text() == "yesterday's answers\n"
    assert sorted(p.name for p in work.iterdir()) == ["answers.csv", "data.csv", "ev.csv", "learn.yaml"]


def test_a_full_device_is_one_line(work, capsys):
    status, _, err = run_cli(capsys, *WRITERS["learn --out"], "/dev/full")
    assert (status, err) == (2, "bprog: /dev/full: cannot write: No space left on device\n")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_the_decision_alone():
    assert output_target("/dev/null").direct and output_target("/dev/stdout").direct
    new = output_target("/tmp/bprog-never-written.csv")
    assert (new.direct, new.path) == (False, Path(os.path.realpath("/tmp")) / "bprog-never-written.csv")
    with pytest.raises(FileError, match="cannot write: it is a block device|cannot write: /dev holds devices"):
        output_target("/dev/loop0" if os.path.exists("/dev/loop0") else "/dev/no-such-device")


def test_koala_logs_go_through_the_writer(work):
    from koala.recording import CsvRecorder

    device = null_copy(work / "log.csv")
    with CsvRecorder(device, opener=open_stream) as log:
        log.write({"dir": 1, "prox": 0})
    assert stat.S_ISCHR(os.lstat(device).st_mode)
    with CsvRecorder(work / "run.csv", opener=open_stream) as log:
        log.write({"dir": 1, "prox": 0})
        assert (work / "run.csv").read_text() == "dir,prox\n1,0\n"  # flushed as written, in place
    with pytest.raises(FileError, match="is a folder"):
        CsvRecorder(work, opener=open_stream)
    atomic_write(work / "log.csv", "into the device\n")
    assert stat.S_ISCHR(os.lstat(device).st_mode)


def test_koala_sim_writes_its_log_into_a_device_and_refuses_what_may_not_be_written(work, capsys):
    from koala.cli import main

    for name in ("null", "null.mcap"):  # a CSV log and an MCAP recording
        device = null_copy(work / name)
        assert main(["sim", "--steps", "5", "--prox", "0", "--out", str(device), "--quiet"]) == 0
        assert stat.S_ISCHR(os.lstat(device).st_mode)
    capsys.readouterr()
    (work / "folder.mcap").mkdir()
    for target, says in (("", "'' is not a file name"), ("/proc/self/x.csv", "it is under /proc"),
                         (str(work / "folder.mcap"), "is a folder")):
        assert main(["sim", "--steps", "5", "--prox", "0", "--out", target, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("koala sim: ") and says in err and err.count("\n") == 1, err


def test_bprog_s_own_file_replaces_a_fifo_or_a_link_in_its_place_never_writing_into_them(tmp_path):
    fifo, link, elsewhere = tmp_path / "entry.bpc", tmp_path / "linked.bpc", tmp_path / "bashrc"
    os.mkfifo(fifo)
    elsewhere.write_text("the user's file\n")
    link.symlink_to(elsewhere)
    code = ("import sys; from bprog.outputs import atomic_write; "
            "[atomic_write(p, 'entry', own_file=True) for p in sys.argv[1:]]")
    done = subprocess.run([sys.executable, "-c", code, str(fifo), str(link)], capture_output=True, text=True,
                          timeout=30)  # a FIFO opened for writing would block: the timeout would say so
    assert done.returncode == 0, done.stderr
    assert fifo.read_text() == "entry" and link.read_text() == "entry" and not link.is_symlink()
    assert elsewhere.read_text() == "the user's file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bashrc", "entry.bpc", "linked.bpc"]
