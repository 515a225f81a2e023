"""The real-serial path (pyserial) against a pseudo-terminal with a scripted peer."""

from __future__ import annotations

import pytest

from koala import protocol
from koala.errors import PartialReply, ReplyTimeout, TransportError, WrongValueCount
from koala.firmware import SimulatedKoala
from koala.robot import KoalaRobot
from koala.sim import Arena, Simulator
from koala.transport import SerialTransport


pytest.importorskip("serial")


def open_robot(peer, timeout: float = 0.3) -> KoalaRobot:
    return KoalaRobot(SerialTransport(peer.path), timeout=timeout)


def test_every_command_over_a_pty_with_the_simulated_firmware(peer_factory):
    firmware = SimulatedKoala(Simulator(Arena.single_wall(), rng=3))
    firmware.simulator.place_at_location(0, 2)
    peer = peer_factory(lambda line: [firmware.execute(line)])
    robot = open_robot(peer)
    try:
        assert robot.version() == protocol.Version("sim-1", "1")
        robot.set_speeds(-29, 29)
        assert robot.read_speeds() == protocol.Speeds(-29, 29)
        robot.set_counters(100, -100)
        assert robot.read_counters() == protocol.Counters(100, -100)
        proximity = robot.read_proximity()
        assert proximity.shape == (16,) and proximity[0] > 400  # the wall is 9 cm from the nose
        assert robot.read_ambient().shape == (16,)
    finally:
        robot.close()
    assert peer.received == [b"B", b"D,-29,29", b"E", b"G,100,-100", b"H", b"N", b"O"]


def test_line_settings_are_the_koalas(peer_factory):
    peer = peer_factory(lambda line: [])
    transport = SerialTransport(peer.path)
    port = transport._port
    try:
        assert (port.baudrate, port.bytesize, port.parity, port.stopbits) == (38400, 8, "N", 2)
    finally:
        transport.close()
        transport.close()  # closing twice is harmless


def test_reply_arriving_in_slow_chunks_is_reassembled(peer_factory):
    reply = protocol.encode_reply("N", tuple(range(16)))
    peer = peer_factory(lambda line: [reply[:7], reply[7:30], reply[30:]], chunk_delay=0.03)
    robot = open_robot(peer, timeout=1.0)
    try:
        assert list(robot.read_proximity()) == list(range(16))
    finally:
        robot.close()


def test_lone_cr_terminator_is_accepted(peer_factory):
    peer = peer_factory(lambda line: [b"e,5,6\r"])
    robot = open_robot(peer)
    try:
        assert robot.read_speeds() == protocol.Speeds(5, 6)
        assert robot.read_speeds() == protocol.Speeds(5, 6)
    finally:
        robot.close()


def test_silence_is_a_timeout(peer_factory):
    peer = peer_factory(lambda line: [])
    robot = open_robot(peer, timeout=0.1)
    try:
        with pytest.raises(ReplyTimeout, match="no reply to N"):
            robot.read_proximity()
    finally:
        robot.close()


def test_cut_reply_is_partial(peer_factory):
    peer = peer_factory(lambda line: [b"n,1,2,3"])
    robot = open_robot(peer, timeout=0.1)
    try:
        with pytest.raises(PartialReply):
            robot.read_proximity()
    finally:
        robot.close()


def test_wrong_count_over_the_wire(peer_factory):
    peer = peer_factory(lambda line: [b"h,1\r\n"])
    robot = open_robot(peer)
    try:
        with pytest.raises(WrongValueCount):
            robot.read_counters()
    finally:
        robot.close()


def test_missing_port_is_a_transport_error():
    with pytest.raises(TransportError, match="cannot open serial port /dev/does-not-exist"):
        SerialTransport("/dev/does-not-exist")


def test_cli_protocol_check_prints_parsed_replies(peer_factory, capsys):
    from koala.cli import main

    firmware = SimulatedKoala(Simulator(Arena.single_wall(), rng=0))
    firmware.simulator.place_at_location(3, 1)
    peer = peer_factory(lambda line: [firmware.execute(line)])
    assert main(["protocol-check", "--port", peer.path]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "B: Version(firmware='sim-1', protocol='1')"
    assert out[1].startswith("N: SensorValues(letter='N', values=(")
    assert out[2] == "H: Counters(left=0, right=0)"
    assert peer.received == [b"B", b"N", b"H"]


def test_cli_protocol_check_names_the_failing_command(peer_factory, capsys):
    from koala.cli import main

    def script(line: bytes) -> list[bytes]:
        return [b"b,1,2\r\n"] if line == b"B" else [b"n,1,2\r\n"]

    peer = peer_factory(script)
    assert main(["protocol-check", "--port", peer.path, "--timeout", "0.2"]) == 1
    captured = capsys.readouterr()
    assert captured.out == "B: Version(firmware='1', protocol='2')\n"
    lines = captured.err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("koala protocol-check: N: WrongValueCount:")


def test_cli_run_drives_a_robot_over_a_pty_and_stops_it(peer_factory, tmp_path, capsys):
    from koala.cli import main
    from koala.recording import read_log

    firmware = SimulatedKoala(Simulator(Arena.single_wall(), rng=0))
    firmware.simulator.place_at_location(0, 1)
    peer = peer_factory(lambda line: [firmware.execute(line)])
    out = tmp_path / "run.csv"
    assert main(["run", "--port", peer.path, "--steps", "3", "--out", str(out)]) == 0
    assert "3 steps" in capsys.readouterr().out
    assert len(read_log(out)["t"]) == 3
    assert peer.received[-1] == b"D,0,0"

