"""Scale-out inputs (issue 24): --workers, --scheduler and --connect-timeout checked before anything starts,
and bogus schedulers (nothing listening, a silent peer, a web server, a peer claiming an 8 GiB first message)
refused in one line naming the address, within the connect timeout and bounded memory (docs/security.md).

The bogus peers are served from this process on 127.0.0.1; bprog runs in a child under a 1 GiB address-space
limit (tests/sandbox.py). A real scheduler is tests/test_scale_cluster.py's.
"""

from __future__ import annotations

import http.server
import os
import socket
import struct
import threading
from contextlib import contextmanager
from typing import Iterator

import pytest

from bprog.scale.options import (CONNECT_TIMEOUT, MAX_CONNECT_TIMEOUT, PROTOCOLS, WORKERS_PER_CPU, Scheduler,
                                 max_workers, parse_scheduler)
from bprog.scale.probe import GREETING_BYTES

from conftest import ROOT, run_cli
from sandbox import MEMORY, run_batch

SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
DOC = ROOT / "docs" / "security.md"


def batch(*options: str) -> tuple[str, ...]:
    return ("ask", SPRINKLER, "P(Rain | Wet)", "--batch", "ev.csv", "--out", "o.csv", *options)


@pytest.mark.parametrize("options, message", [
    (("--scheduler", "tcp://[::1"), "--scheduler 'tcp://[::1': an IPv6 address opened with [ is never closed with ]"),
    (("--scheduler", "ucx://10.0.0.1:13337"), "--scheduler 'ucx://10.0.0.1:13337': protocol 'ucx' is not supported; "
                                              "supported: tcp://"),
    (("--scheduler", "tcp://127.0.0.1:99999999999999999999"),
     "--scheduler 'tcp://127.0.0.1:99999999999999999999': expected a port from 1 to 65535 after the host "
     "(tcp://HOST:PORT), got '99999999999999999999'"),
    (("--scheduler", "tcp://127.0.0.1:0"), "--scheduler 'tcp://127.0.0.1:0': expected a port from 1 to 65535 after the host (tcp://HOST:PORT), got '0'"),
    (("--scheduler", "tcp://[::g]:8786"), "--scheduler 'tcp://[::g]:8786': '::g' is not an IPv6 address"),
    (("--scheduler", "tcp://a b:8786"), "--scheduler 'tcp://a b:8786': 'a b' is not a host name or an IPv4 address"),
    (("--scheduler", "127.0.0.1:8786"), "--scheduler '127.0.0.1:8786': expected a scheduler address tcp://HOST:PORT"),
    (("--workers", "100000"), f"--workers 100000: expected a whole number from 1 to {max_workers()} "
                              f"({WORKERS_PER_CPU} x the {os.cpu_count()} CPUs)"),
    (("--workers", "99999999999999999999"), "--workers 99999999999999999999: expected a whole number from 1 to"),
    (("--workers", "0"), "--workers 0: expected a whole number from 1 to"),
    (("--workers", "-1"), "--workers '-1': expected a whole number from 1 to"),
    (("--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "0"),
     "--connect-timeout '0': expected seconds from 0.1 to 600"),
    (("--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "nan"), "--connect-timeout 'nan': expected seconds"),
    (("--workers", "2", "--connect-timeout", "3"), "--connect-timeout goes with --scheduler ADDRESS"),
])
def test_scale_out_options_are_refused_in_one_line_before_anything_starts(tmp_path, capsys, monkeypatch, options,
                                                                         message):
    monkeypatch.chdir(tmp_path)  # no ev.csv: the options are refused before the spec or the evidence is read
    threads = threading.active_count()
    status, out, err = run_cli(capsys, *batch(*options))
    assert (status, out, err.count("\n")) == (2, "", 1), err
    assert err.startswith(f"bprog: {message}"), err
    assert threading.active_count() == threads and not (tmp_path / "o.csv").exists()


def test_addresses_are_read_as_the_docs_say():
    assert parse_scheduler("tcp://[::1]:8786") == Scheduler("tcp", "::1", 8786)
    assert parse_scheduler("TCP://scheduler-1.example.org:65535").text == "tcp://scheduler-1.example.org:65535"
    assert parse_scheduler("tcp://[::1]:1").text == "tcp://[::1]:1"
    text = DOC.read_text()
    section = text[text.index("## Scale-out inputs"):]
    section = " ".join(section[:section.index("\n## ", 1)].split())
    assert f"| `--workers` | a whole number from 1 to {WORKERS_PER_CPU} x the CPU count | the CPU count |" in section
    assert (f"| `--connect-timeout` | seconds from 0.1 to {MAX_CONNECT_TIMEOUT:g}, with `--scheduler` | "
            f"{CONNECT_TIMEOUT:g} |") in section
    assert PROTOCOLS == ("tcp",) and "The only protocol is `tcp://`" in section
    assert f"must be at most {GREETING_BYTES // 1024} KiB" in section


@contextmanager
def bogus_peers() -> Iterator[dict[str, int]]:
    """Ports on 127.0.0.1: nothing listening, a silent peer, a web server, a peer claiming an 8 GiB message."""
    closed = socket.create_server(("127.0.0.1", 0))
    nothing = closed.getsockname()[1]
    closed.close()
    silent = socket.create_server(("127.0.0.1", 0))  # listens (the kernel completes connections), never speaks
    web = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    huge = socket.create_server(("127.0.0.1", 0))
    stop = threading.Event()

    def claim_8_gib() -> None:
        connection, _ = huge.accept()
        with connection:
            connection.sendall(struct.pack("<Q", 8 << 30) + b"\0" * (1 << 20))
            stop.wait(30)

    threads = [threading.Thread(target=web.serve_forever, daemon=True),
               threading.Thread(target=claim_8_gib, daemon=True)]
    for thread in threads:
        thread.start()
    try:
        yield {"nothing": nothing, "silent": silent.getsockname()[1], "web": web.server_address[1],
               "huge": huge.getsockname()[1]}
    finally:
        stop.set()
        web.shutdown()
        for server in (silent, huge, web.socket):
            server.close()
        for thread in threads:
            thread.join(10)


def test_bogus_schedulers_fail_in_one_line_within_the_timeout_and_bounded_memory(tmp_path):
    (tmp_path / "ev.csv").write_text("Wet\nwet\n")
    with bogus_peers() as ports:
        cases = [(batch("--scheduler", f"tcp://127.0.0.1:{ports[name]}", "--connect-timeout", "1"), "")
                 for name in ("nothing", "silent", "web", "huge")]
        runs = run_batch(cases, tmp_path)
    address = {name: f"tcp://127.0.0.1:{port}" for name, port in ports.items()}
    expected = {
        "nothing": f"bprog: cannot reach the dask scheduler at {address['nothing']}: Connection refused",
        "silent": f"bprog: --scheduler {address['silent']}: no greeting within the connect timeout of 1 s: not a "
                  "dask scheduler, or one too busy (--connect-timeout SECONDS waits longer)",
        "web": f"bprog: --scheduler {address['web']}: no greeting within the connect timeout of 1 s",
        "huge": f"bprog: --scheduler {address['huge']}: the peer's first message claims 8,589,934,592 bytes, where a "
                f"dask scheduler's greeting takes at most {GREETING_BYTES:,}: not a dask scheduler",
    }
    for (name, message), run in zip(expected.items(), runs):
        assert (run.status, run.out, run.err.count("\n")) == (2, "", 1), (name, run.err)
        assert run.err.startswith(message), (name, run.err)
        assert run.seconds < 1 + 3, (name, run.seconds)  # the timeout, and dask's import on the first
    assert runs[0].peak_kb * 1024 < MEMORY / 2
    assert not (tmp_path / "o.csv").exists()
