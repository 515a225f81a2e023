"""MCAP recordings (issue 29): what the mcap package's own reader finds in one, conversions both ways, a run
killed with SIGKILL while recording, a map behaviour's belief and decision, the extra when it is missing, and
bad input (one line, exit status 2, nothing written)."""

from __future__ import annotations

import io
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from jsonschema import Draft202012Validator
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from conftest import ROOT
from koala.cli import main
from koala.errors import LogError
from koala.mcap_log import read_mcap
from koala.recording import read_log
from koala.run_file import csv_text

PROXIMITY = [f"px{i}" for i in range(16)]


def messages(path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of every message, read through the file's summary (its chunk index)."""
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        return [(channel.topic, message.log_time, message.data) for _, channel, message in reader.iter_messages()]


def decoded(path, topic: str) -> list[tuple[int, dict]]:
    return [(t, json.loads(data)) for name, t, data in messages(path) if name == topic]


def valid_messages(path) -> int:
    """How many messages the recording has, each checked against its channel's JSON schema (else it raises)."""
    with open(path, "rb") as handle:
        summary = make_reader(handle).get_summary()
    validators = {c.topic: Draft202012Validator(json.loads(summary.schemas[c.schema_id].data))
                  for c in summary.channels.values()}
    found = messages(path)
    for topic, _, data in found:
        validators[topic].validate(json.loads(data))
    return len(found)


@pytest.fixture(scope="module")
def random_run(tmp_path_factory):
    """`koala run random --sim --steps 300 --seed 1`, recorded as MCAP and as CSV (the same run twice)."""
    folder = tmp_path_factory.mktemp("random-run")
    for suffix in ("mcap", "csv"):
        assert main(["run", "random", "--sim", "--steps", "300", "--seed", "1", "--out",
                     str(folder / f"run.{suffix}")]) == 0
    return folder


def test_the_mcap_reader_finds_300_steps_with_foxglove_schemas(random_run, capsys):
    path = random_run / "run.mcap"
    with open(path, "rb") as handle:
        summary = make_reader(handle).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    schemas = {topic: summary.schemas[c.schema_id] for topic, c in channels.items()}
    assert schemas["/koala/pose"].name == "foxglove.PoseInFrame"
    assert schemas["/koala/arena"].name == "foxglove.SceneUpdate"
    assert all(c.message_encoding == "json" for c in channels.values())
    assert all(s.encoding == "jsonschema" and json.loads(s.data)["title"] == s.name for s in schemas.values())
    assert summary.statistics.channel_message_counts[channels["/koala/proximity"].id] == 300
    proximity = decoded(path, "/koala/proximity")
    steps = decoded(path, "/koala/step")
    log = read_log(random_run / "run.csv")
    assert len(proximity) == 300 and all(len(m["readings"]) == 16 for _, m in proximity)
    assert np.array_equal([m["readings"] for _, m in proximity], np.column_stack([log[c] for c in PROXIMITY]))
    times = [t for t, _ in proximity]
    assert all(b > a for a, b in zip(times, times[1:]))
    assert times == [round(m["t"] * 1e9) for _, m in steps] == [k * 100_000_000 for k in range(300)]
    for (t, pose), (_, step) in zip(decoded(path, "/koala/pose"), steps):
        q = pose["pose"]["orientation"]
        assert pose["frame_id"] == "arena" and pose["timestamp"] == {"sec": t // 10**9, "nsec": t % 10**9}
        assert (pose["pose"]["position"]["x"], pose["pose"]["position"]["y"]) == (step["x"], step["y"])
        assert math.isclose(2 * math.atan2(q["z"], q["w"]), step["heading"], abs_tol=1e-12)
    assert valid_messages(path) == 300 * 4 + 1  # step, proximity, motors, pose; the arena once
    [(t, arena)] = decoded(path, "/koala/arena")
    walls = arena["entities"][0]
    assert t == 0 and walls["id"] == "walls"  # the single wall, from (-3, 0) to (3, 0)
    assert walls["lines"][0]["points"] == [{"x": -3.0, "y": 0.0, "z": 0.0}, {"x": 3.0, "y": 0.0, "z": 0.0}]


def test_converting_the_csv_gives_the_same_messages_and_back_the_same_csv(random_run, capsys):
    folder = random_run
    assert main(["convert", str(folder / "run.csv"), str(folder / "converted.mcap"), "--arena", "single_wall"]) == 0
    assert messages(folder / "converted.mcap") == messages(folder / "run.mcap")
    assert main(["convert", str(folder / "run.mcap"), str(folder / "back.csv")]) == 0
    assert (folder / "back.csv").read_bytes() == (folder / "run.csv").read_bytes()
    assert capsys.readouterr().out.splitlines() == [
        f"300 steps: {folder / 'run.csv'} -> {folder / 'converted.mcap'}",
        f"300 steps: {folder / 'run.mcap'} -> {folder / 'back.csv'}"]


def test_the_phases_of_koala_sim_follow_each_other_in_log_time(tmp_path, capsys):
    out = tmp_path / "sim.mcap"
    assert main(["sim", "--steps", "4", "--prox", "0", "2", "--out", str(out), "--quiet"]) == 0
    steps = decoded(out, "/koala/step")
    assert [m["t"] for _, m in steps] == [0.0, 0.1, 0.2, 0.3] * 2  # each phase restarts t
    assert [m["phase"] for _, m in steps] == [0] * 4 + [1] * 4
    assert [t // 100_000_000 for t, _ in steps] == list(range(8))  # the second phase goes on one period later


def test_a_map_behaviour_records_the_belief_and_decision_of_each_step(tmp_path, learned_koala, capsys):
    import bprog

    program = learned_koala["plain"]
    program.save(tmp_path / "map.yaml")
    for suffix in ("mcap", "csv"):
        assert main(["run", "obstacle_avoidance", "--sim", "--steps", "40", "--seed", "4", "--map",
                     str(tmp_path / "map.yaml"), "--out", str(tmp_path / f"oa.{suffix}")]) == 0
    run = read_mcap((tmp_path / "oa.mcap").read_bytes(), "oa.mcap")
    assert valid_messages(tmp_path / "oa.mcap") == 40 * 6 + 1  # step, proximity, motors, pose, belief, decision
    assert csv_text(run) == (tmp_path / "oa.csv").read_text()  # recording the belief does not change the run
    localisation = program.question(("Dir", "Prox"), tuple(f"Px{i}" for i in range(16)))
    behaviour = program.question(("Rot",), ("Dir", "Prox", "Dir_next", "Prox_next"))
    for k in (0, 17, 39):
        record, belief, decision = run.records[k], run.beliefs[k], run.decisions[k]
        assert belief["variables"] == ["Dir", "Prox"] and belief["values"] == [list(range(-5, 7)), [0, 1, 2]]
        readings = {f"Px{i}": record[f"px{i}"] for i in range(16)}
        expected = localisation.at(localisation.index_of(**readings)).probs.ravel()
        assert np.allclose(belief["probabilities"], expected, rtol=1e-9, atol=1e-15)
        drawn = belief["probabilities"][(record["est_dir"] + 5) * 3 + record["est_prox"]]
        assert drawn > 0  # the location acted on was drawn from this belief
        asked = behaviour.at(behaviour.index_of(Dir=record["est_dir"], Prox=record["est_prox"],
                                                Dir_next=record["goal_dir_next"], Prox_next=record["goal_prox_next"]))
        assert decision["values"] == [[-1, 0, 1]] and decision["chosen"] == record["rot"]
        assert np.allclose(decision["probabilities"], asked.probs, rtol=1e-9, atol=1e-15)
        assert decision["probabilities"][record["rot"] + 1] > 0
    assert isinstance(program, bprog.Program)


def test_a_run_killed_by_sigkill_reads_back_to_its_last_complete_step(tmp_path, capsys):
    out = tmp_path / "killed.mcap"
    child = subprocess.Popen([sys.executable, "-m", "koala.cli", "run", "random", "--sim", "--steps", "100000",
                              "--seed", "3", "--out", str(out)], cwd=ROOT, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while (not out.exists() or out.stat().st_size < 60_000) and time.monotonic() < deadline \
                and child.poll() is None:
            time.sleep(0.05)
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=30)
        child.stderr.close()
    assert child.returncode == -signal.SIGKILL
    data = out.read_bytes()
    run = read_mcap(data, str(out), partial=True)
    assert not run.closed and len(run) >= 40
    # mcap's own summary-less reader finds the same steps, then the end of the file where the summary would be
    found = []
    try:
        for record in StreamReader(io.BytesIO(data)).records:
            found.append(record)
    except EndOfFile:
        pass
    steps = [r for r in found if type(r).__name__ == "Message" and r.log_time in set(run.log_times)]
    assert len({r.log_time for r in steps}) == len(run)
    # every step read back is the step the same run, not killed, records
    assert main(["run", "random", "--sim", "--steps", str(len(run)), "--seed", "3", "--out",
                 str(tmp_path / "whole.csv")]) == 0
    assert csv_text(run) == (tmp_path / "whole.csv").read_text()
    try:
        read_mcap(data, str(out))
        torn = False
    except LogError:  # the kill came in the middle of a step's write: the file ends inside a record
        torn = True
    capsys.readouterr()
    status = main(["view", str(out), "-o", str(tmp_path / "killed.html")])
    err = capsys.readouterr().err
    if torn:
        assert status == 2 and "truncated" in err and not (tmp_path / "killed.html").exists()
    else:
        assert status == 0 and err == (f"koala view: {out} was not closed (the run was stopped before its end); its "
                                       f"{len(run)} complete steps were read\n")
