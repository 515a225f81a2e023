"""The koala CLI's simulator commands, the exploration run and CSV logs."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bprog import BprogError
from koala.cli import main
from koala.calibration import record_placement, record_placements
from koala.random_behaviour import RandomRotPolicy, explore
from koala.recording import CsvRecorder, read_log
from koala.sim import Arena, Simulator


def test_sim_command_writes_the_documented_columns(tmp_path, capsys):
    out = tmp_path / "log.csv"
    assert main(["sim", "--steps", "40", "--out", str(out), "--seed", "3"]) == 0
    assert "120 steps" in capsys.readouterr().out
    log = read_log(out)
    for column in ["t", "rot", "left", "right", "dir", "prox", "phase", *(f"px{i}" for i in range(16))]:
        assert column in log
    assert len(log["t"]) == 120
    for phase, prox in enumerate((0, 1, 2)):
        rows = log["phase"] == phase
        assert np.all(log["prox"][rows] == prox)
        assert log["t"][rows][:3] == pytest.approx([0.0, 0.1, 0.2])
    assert set(np.unique(log["rot"])) <= {-1, 0, 1}
    assert np.all(log["left"] == 29 * log["rot"]) and np.all(log["right"] == -29 * log["rot"])


def test_exploration_holds_each_rot_for_one_second_and_is_reproducible():
    def run(seed: int) -> dict[str, np.ndarray]:
        buffer = io.StringIO()
        explore(100, rng=seed, prox_values=(1,), recorder=CsvRecorder(buffer))
        buffer.seek(0)
        return read_log(buffer)

    log = run(5)
    rot = log["rot"]
    assert all(len(set(rot[k : k + 10])) == 1 for k in range(0, 100, 10))
    assert len(set(rot)) > 1
    a, b = run(5), run(6)
    assert np.array_equal(log["px0"], a["px0"]) and not np.array_equal(log["px0"], b["px0"])


def test_random_policy_draws_all_three_rots_uniformly():
    policy = RandomRotPolicy(np.random.default_rng(0), hold_steps=1)
    counts = np.bincount([policy(None, 0.0).info["rot"] + 1 for _ in range(3000)])
    assert np.all(np.abs(counts - 1000) < 100)


def test_exploration_rejects_bad_prox():
    with pytest.raises(ValueError):
        explore(1, prox_values=(3,))


def test_record_placement_gives_50_readings_per_location():
    sim = Simulator(Arena.single_wall(), rng=0)
    readings = record_placement(sim, -3, 2)
    assert readings.shape == (50, 16)
    assert readings[:, 4:6].mean() > 300  # left side sensors face the wall 10 cm away
    assert readings[:, 12:14].mean() < 30
    assert sim.time == pytest.approx(5.0)
    data = record_placements(sim, samples=2, prox_values=(0,))
    assert sorted(data) == [(d, 0) for d in range(-5, 7)]


def test_record_placement_refuses_a_misleading_spot():
    sim = Simulator(Arena.box_room(1.0, 1.0, obstacles=()), rng=0)
    with pytest.raises(ValueError, match="gives Dir"):
        record_placement(sim, 0, 0, samples=1, along=0.25)  # the side wall is nearer


def test_calibrate_command(tmp_path, capsys):
    out = tmp_path / "cal.csv"
    assert main(["calibrate", "--samples", "3", "--out", str(out)]) == 0
    log = read_log(out)
    assert len(log["dir"]) == 36 * 3


def test_recorder_flushes_each_row_and_refuses_new_columns(tmp_path):
    path = tmp_path / "r.csv"
    recorder = CsvRecorder(path)
    recorder.write({"t": 0.1, "a": 1, "ok": True})
    assert path.read_text() == "t,a,ok\n0.1,1,1\n"  # on disk before close
    with pytest.raises(ValueError, match="unexpected"):
        recorder.write({"t": 0.2, "a": 1, "ok": True, "b": 2})
    recorder.close()
    log = read_log(path)
    assert log["t"].dtype == float and log["a"].dtype == np.int64


def test_read_log_reports_ragged_rows(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match="line 3"):
        read_log(path)


@pytest.mark.parametrize(
    "argv",
    [
        ["sim", "--steps", "-1", "--out", "x.csv"],
        ["sim", "--out", "x.csv"],
        ["bogus"],
        ["protocol-check", "--port", "/dev/definitely-not-a-port"],
        ["sim", "--steps", "1", "--out", "/nonexistent-dir/x.csv"],
        ["sim", "--steps", "1", "--out", "x.csv", "--hold", "0"],
        ["sim", "--steps", "1", "--out", "x.csv", "--seed", "-1"],
        ["calibrate", "--samples", "0", "--out", "x.csv"],
        ["protocol-check", "--port", "/dev/ttyUSB0", "--timeout", "0"],
    ],
)
def test_cli_errors_are_one_line_exit_2(argv):
    proc = subprocess.run([sys.executable, "-m", "koala.cli", *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
    assert proc.stderr.startswith("koala")


def test_a_bug_is_one_line_asking_for_a_report_and_debug_shows_it(monkeypatch, capsys, tmp_path):
    import koala.cli

    def broken(*args, **kwargs):
        raise RuntimeError("an internal fault")

    monkeypatch.setattr(koala.cli, "explore", broken)
    argv = ["sim", "--steps", "1", "--out", str(tmp_path / "x.csv")]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "report it as a bug" in err and "RuntimeError: an internal fault" in err
    with pytest.raises(RuntimeError, match="an internal fault"):
        main(["--debug", *argv])


def test_a_wrong_behaviour_spec_is_one_located_line_exit_2(tmp_path, capsys):
    path = tmp_path / "b.yaml"
    path.write_text("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\nspeed: 3\ngoal:\n"
                    "  - set: {Dir_next: 0}\n")
    assert main(["run", str(path), "--sim", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert err == f"koala run: {path}:4: unknown key 'speed'; valid: " + err.split("valid: ", 1)[1]
    assert err.count("\n") == 1


def test_read_log_reads_a_path_through_the_file_policy(tmp_path):
    from bprog import DEFAULT_LIMITS, FileError, FilePolicy

    path = tmp_path / "log.csv"
    path.write_text("a,b\n1,2\n3,4\n")
    assert read_log(path, FilePolicy.make())["b"].tolist() == [2, 4]
    with pytest.raises(FileError, match="more than the limit data_bytes"):
        read_log(path, FilePolicy.make(limits=DEFAULT_LIMITS.changed(["data_bytes=8"])))
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    with pytest.raises(BprogError, match="not a regular file|a FIFO"):
        read_log(fifo, FilePolicy.make())  # refused at once, never blocks waiting for a writer


def test_koala_run_takes_allow_path_for_a_behaviour_whose_map_is_elsewhere(tmp_path, capsys):
    from koala.experiment.config import SPECS

    (tmp_path / "beh").mkdir()
    (tmp_path / "maps").mkdir()
    shutil.copy(SPECS / "proximity_map.yaml", tmp_path / "maps" / "proximity_map.yaml")
    text = (SPECS / "behaviours" / "obstacle_avoidance.yaml").read_text()
    behaviour = tmp_path / "beh" / "oa.yaml"
    behaviour.write_text(text.replace("map: ../proximity_map.yaml", "map: ../maps/proximity_map.yaml"))
    argv = ["run", str(behaviour), "--sim", "--steps", "1", "--map", str(tmp_path / "none.yaml")]
    assert main(argv) == 2
    assert "outside" in capsys.readouterr().err  # the behaviour may not name a file beside its folder
    assert main(argv + ["--allow-path", str(tmp_path / "maps")]) == 2
    assert "no learned map at" in capsys.readouterr().err  # the behaviour loaded; the --map is what is missing


def test_koala_run_takes_max_for_the_learned_map(capsys):
    argv = ["run", "obstacle_avoidance", "--sim", "--steps", "1", "--map", "specs/examples/sprinkler.yaml"]
    assert main(argv + ["--max", "spec_bytes=10"]) == 2
    err = capsys.readouterr().err
    assert "spec_bytes" in err and err.count("\n") == 1
