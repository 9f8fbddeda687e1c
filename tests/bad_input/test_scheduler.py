"""``--scheduler`` pointed at servers that are not Dask schedulers: each is told apart within ``--scheduler-timeout``,
with one line naming the address and what to check, and nothing written.

The servers are throwaway ones on 127.0.0.1 (free ports): one that accepts and says nothing, a plain HTTP server,
one that sends garbage at once, one that trickles a byte a second (each keeps the connection open for a minute),
and one that closes every connection at once. The case timer bounds every case (a hang fails it), so no time is
measured here.
"""

import socket
import threading

import pytest
from bad_input_cases import case, case_timeout, check  # noqa: F401 - fixture

from snnctl.motion import bundled_path

HELD_S = 60  # how long a server keeps a connection open: longer than any timeout below


def _serve(kind, stop, conns):
    def on_connection(c):
        try:
            if kind == "http":
                c.recv(1024)
                c.sendall(b"HTTP/1.0 200 OK\r\nContent-Type: text/html\r\nContent-Length: 5\r\n\r\nhello")
            elif kind == "garbage":
                c.sendall(bytes(range(256)) * 4)
            elif kind == "trickle":
                for _ in range(HELD_S):
                    c.sendall(b"\x07")
                    if stop.wait(1.0):
                        return
            elif kind == "close":
                c.close()
                return
            stop.wait(HELD_S)
        except OSError:
            pass

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(8)

    def accept():
        while not stop.is_set():
            try:
                c, _ = s.accept()
            except OSError:
                return
            conns.append(c)
            threading.Thread(target=on_connection, args=(c,), daemon=True).start()

    threading.Thread(target=accept, daemon=True).start()
    return s


KINDS = ("silent", "http", "garbage", "trickle", "close")


@pytest.fixture(scope="module")
def servers():
    stop, conns = threading.Event(), []
    socks = {k: _serve(k, stop, conns) for k in KINDS}
    yield {k: s.getsockname()[1] for k, s in socks.items()}
    stop.set()
    for s in [*socks.values(), *conns]:
        s.close()


FIT = ["fit", "walk", "--dofs", "RightKnee.z", "--no-progress", "--scheduler-timeout", "1", "-o", "{tmp}/c.json"]
# Servers that answer at once (HTTP, garbage, a close) are told apart by their answer, not by the deadline: a
# generous one keeps a loaded machine from turning the answer into a timeout (the silent and trickling ones use
# up their 1 s)
ANSWERS = FIT[:FIT.index("1")] + ["10"] + FIT[FIT.index("1") + 1:]
CHECK = "check the address"

CASES = [
    case("scheduler-silent", FIT + ["--scheduler", "tcp://127.0.0.1:{silent}"], "no Dask scheduler answered at",
         "'tcp://127.0.0.1:", "within 1 s", CHECK),
    case("scheduler-http", ANSWERS + ["--scheduler", "tcp://127.0.0.1:{http}"], "is not a Dask scheduler",
         "another protocol", CHECK),
    case("scheduler-garbage", ANSWERS + ["--scheduler", "127.0.0.1:{garbage}"], "is not a Dask scheduler", CHECK),
    case("scheduler-trickle", FIT + ["--scheduler", "tcp://127.0.0.1:{trickle}"], "127.0.0.1:", CHECK),
    case("scheduler-closes", ANSWERS + ["--scheduler", "tcp://127.0.0.1:{close}"], "closed the connection", CHECK),
    case("batch-scheduler-silent", ["fit", "{tmp}/clips", "--no-progress", "--scheduler-timeout", "1",
                                    "--scheduler", "tcp://127.0.0.1:{silent}", "-o", "{tmp}/outdir"],
         "no Dask scheduler answered", CHECK, files={"clips/a.txt": open(bundled_path("walk")).read()}),
]


@pytest.mark.parametrize("c", CASES)
def test_not_a_scheduler(c, servers, tmp_path, capsys):
    check(c, tmp_path, capsys, **{k: str(v) for k, v in servers.items()})
    assert not (tmp_path / "c.json").exists() and not (tmp_path / "outdir").exists()


@pytest.mark.parametrize("kind", KINDS)
def test_library_connect_honours_its_timeout(kind, servers):
    from snnctl.errors import SchedulerError
    from snnctl.search import connect

    address = f"tcp://127.0.0.1:{servers[kind]}"
    with pytest.raises(SchedulerError, match=address.replace(".", r"\.")):
        connect(address, timeout=0.5)
