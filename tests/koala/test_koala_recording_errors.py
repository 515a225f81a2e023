"""Bad recordings given to koala view and koala convert: one line naming the file and what is wrong, exit
status 2, nothing written; and the robotics extra: imported only for an .mcap file, and named when missing."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest
from mcap.writer import Writer

from conftest import ROOT
from koala.cli import main


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    folder = tmp_path_factory.mktemp("good")
    for suffix in ("mcap", "csv"):
        assert main(["run", "random", "--sim", "--steps", "30", "--seed", "5", "--out", str(folder / f"r.{suffix}")]) == 0
    return folder


def _other_tools_mcap() -> bytes:
    out = io.BytesIO()
    writer = Writer(out)
    writer.start()
    schema = writer.register_schema("Temperature", "jsonschema", b'{"type": "object"}')
    channel = writer.register_channel("/weather", "json", schema)
    writer.add_message(channel, log_time=1, data=b'{"celsius": 21}', publish_time=1)
    writer.finish()
    return out.getvalue()


def _bad_step(good_mcap: bytes) -> bytes:
    """The recording with the first step's readings renamed (the same length, so every record still parses)."""
    return good_mcap.replace(b'{"readings":[', b'{"readingz":[', 1)


CASES = {  # name: (file name, content (None: no file), what the one line says after the file's name)
    "missing": ("absent.mcap", None, "no such file"),
    "empty mcap": ("e.mcap", b"", "empty file: not an MCAP recording"),
    "empty csv": ("e.csv", b"", "empty file: no header row"),
    "garbage mcap": ("g.mcap", b"PK\x03\x04 this is a zip, not a recording" * 20, "not an MCAP file"),
    "garbage csv": ("g.csv", bytes(range(256)) * 4, "not UTF-8 text"),
    "header-only csv": ("h.csv", b"t,px0\n", "no step"),
    "csv without readings": ("n.csv", b"t,left,right\n0.0,1,2\n", "no column px0"),
    "csv reading out of range": ("o.csv", None, "px3 is 2000, not a reading"),
    "truncated mcap": ("cut.mcap", None, "truncated: the file ends inside the record at byte"),
    "truncated csv": ("cut.csv", None, "fields, header has"),
    "magic only": ("m.mcap", b"\x89MCAP0\r\n", "truncated: the file ends inside its MCAP header"),
    "not koala's": ("w.mcap", _other_tools_mcap(), "not a koala recording: it has no /koala/step channel"),
    "bad reading in mcap": ("b.mcap", None, "/koala/proximity must hold readings, 16 integers 0..1023"),
    "unknown suffix": ("r.txt", b"t\n0\n", "a CSV log (.csv) or an MCAP recording (.mcap), not .txt"),
}


def _content(name: str, good) -> bytes | None:
    whole_mcap, whole_csv = (good / "r.mcap").read_bytes(), (good / "r.csv").read_bytes()
    if name == "csv reading out of range":
        header, first, *rest = whole_csv.decode().split("\n")
        cells = first.split(",")
        cells[header.split(",").index("px3")] = "2000"
        return "\n".join([header, ",".join(cells), *rest]).encode()
    derived = {"truncated mcap": whole_mcap[: len(whole_mcap) // 2], "truncated csv": whole_csv[: len(whole_csv) // 2],
               "bad reading in mcap": _bad_step(whole_mcap)}
    return derived.get(name, CASES[name][1])


@pytest.mark.parametrize("command", ["view", "convert"])
@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_recording_is_one_line_exit_2_and_nothing_written(case, command, good, tmp_path, capsys):
    name, _, said = CASES[case]
    path = tmp_path / name
    content = _content(case, good)
    if content is not None:
        path.write_bytes(content)
    out = tmp_path / ("out.html" if command == "view" else "out.csv" if name.endswith(".mcap") else "out.mcap")
    argv = ["view", str(path), "-o", str(out)] if command == "view" else ["convert", str(path), str(out)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"koala {command}: {path}") and said in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ([name] if content is not None else [])


def test_convert_and_view_name_the_valid_arenas(good, tmp_path, capsys):
    assert main(["view", str(good / "r.csv"), "-o", str(tmp_path / "p.html"), "--arena", "moon"]) == 2
    assert capsys.readouterr().err == ("koala view: ArenaError: unknown arena 'moon'; valid: single_wall, box_room, "
                                       "ball_room, lamp_room\n")
    assert main(["view", str(good / "r.mcap"), "-o", str(tmp_path / "p.html"), "--arena", "box_room"]) == 2
    assert "holds its own arena" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_without_the_extra_an_mcap_output_is_one_line_naming_it(tmp_path, monkeypatch, capsys):
    for module in ("mcap", "mcap.writer", "mcap.stream_reader"):
        monkeypatch.setitem(sys.modules, module, None)  # what an install without the extra imports
    line = ("MCAP recordings need the optional extra 'robotics' (the mcap package): "
            "pip install -e '.[robotics]'\n")
    for argv in (["run", "random", "--sim", "--steps", "3", "--out", str(tmp_path / "r.mcap")],
                 ["sim", "--steps", "3", "--out", str(tmp_path / "s.mcap")],
                 ["view", str(tmp_path / "r.mcap"), "-o", str(tmp_path / "r.html")]):
        assert main(argv) == 2
        assert capsys.readouterr().err == f"koala {argv[0]}: {line}"
    assert list(tmp_path.iterdir()) == []


def test_mcap_is_imported_only_for_an_mcap_file(tmp_path):
    script = ("import sys\nfrom koala.cli import main\n"
              f"main(['run', 'random', '--sim', '--steps', '3', '--out', {str(tmp_path / 'r.csv')!r}])\n"
              f"main(['view', {str(tmp_path / 'r.csv')!r}, '-o', {str(tmp_path / 'r.html')!r}])\n"
              "print(sorted(m for m in sys.modules if m.split('.')[0] in ('mcap', 'lz4', 'zstandard')))\n"
              f"main(['run', 'random', '--sim', '--steps', '3', '--out', {str(tmp_path / 'r.mcap')!r}])\n"
              "print('mcap' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-3:] == ["[]", f"3 steps (0.0 simulated min), 0 collisions -> {tmp_path / 'r.mcap'}",
                                             "True"]
