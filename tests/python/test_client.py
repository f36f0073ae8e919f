"""oldex.Client against a real oldex-server: sessions, streamed training with
acknowledgements, classify, events, contexts and trees, export and import, and errors that
say what and where.  (TLS and tokens: tests/integration/security_test.cc runs the example
client, which is built on this one.)"""

import math

import grpc
import pytest

import oldex
from oldex import Client, ServerError, sequence


def performance(name, robot, sequence_id, phase, label=None):
    cycles, base = (2, 40.0) if name == "waving" else (1, 120.0)
    swing = [30.0 * math.sin(2 * math.pi * cycles * f / 15 + phase) for f in range(15)]
    return sequence(name if label is None else label, robot, sequence_id,
                    {"theta2": [base + s for s in swing], "theta3": [90.0 + s / 2 for s in swing]})


def iteration(robot, first_id):
    return [performance(name, robot, first_id + 5 * i + k, 0.1 * k)
            for i, name in enumerate(("waving", "cheer")) for k in range(5)]


def test_a_session_learns_classifies_and_reports_what_it_found(server):
    with Client(server, timeout=20) as c:
        created = c.create_session("lab", rule="paper", warmup=2)
        assert created.config.oldex.rule == oldex.v1.context_pb2.RULE_PAPER
        acks = list(c.stream_train("lab", [(iteration("r1", 1), 0), ([], 1)]))
        assert [a.request_id for a in acks] == [1, 2]
        assert acks[0].accepted == 10 and acks[1].iterations_ended == 1
        # A retry is acknowledged and trained once.
        again = c.train("lab", iteration("r1", 1), end_iteration=1, request_id=7)
        assert again.duplicates == 10 and again.accepted == 0 and again.request_id == 7

        answer = c.classify("lab", performance("waving", "r1", 0, 0.05, label=""))
        assert answer.label == "waving" and answer.context == 0
        best = c.classify("lab", performance("cheer", "r1", 0, 0.05, label=""), best=True)
        assert best.label == "cheer" and best.candidates

        assert [s.name for s in c.sessions()] == ["lab"]
        assert c.session("lab").iterations_ended == 1
        contexts = c.contexts("lab")
        assert len(contexts) == 1 and contexts[0].id == 0
        assert c.tree("lab").startswith("theta")
        assert "digraph" in c.tree("lab", context=0, format="dot")
        assert c.tree("lab", format="proto").nodes
        events = list(c.events("lab"))
        assert [e.context.kind for e in events] == [oldex.v1.context_pb2.EVENT_KIND_START]
        assert Client.to_dict(events[0])["context"]["kind"] == "EVENT_KIND_START"

        exported = c.export_session("lab")
        imported = c.import_session(exported, rename_to="copy")
        assert imported.name == "copy" and imported.sequences == 10
        assert c.tree("copy") == c.tree("lab")
        c.delete_session("copy")
        assert [s.name for s in c.sessions()] == ["lab"]


def test_following_events_ends_when_its_time_is_up(server):
    with Client(server) as c:
        c.create_session("watch")
        c.train("watch", iteration("r1", 1), end_iteration=1)
        got = list(c.events("watch", follow=True, timeout=1.5))
        assert len(got) == 1


def test_refusals_and_an_absent_server_raise_server_errors_that_say_where(server):
    with Client(server) as c:
        with pytest.raises(ServerError) as refused:
            c.classify("nosuch", performance("waving", "r1", 0, 0.0, label=""))
        assert refused.value.code == grpc.StatusCode.NOT_FOUND
        assert f"oldex-server at {server} refused Classify (NOT_FOUND)" in str(refused.value)
        assert "nosuch" in refused.value.details
        c.create_session("twice")
        with pytest.raises(ServerError, match="ALREADY_EXISTS"):
            c.create_session("twice")
        with pytest.raises(ValueError, match="rule='median'"):
            c.create_session("bad", rule="median")
    with pytest.raises(ServerError) as down:
        Client("127.0.0.1:1", timeout=2).sessions()
    assert down.value.unreachable
    assert str(down.value).startswith("cannot reach oldex-server at 127.0.0.1:1: ")


def test_the_server_address_comes_from_the_environment(server, monkeypatch):
    monkeypatch.setenv("OLDEX_SERVER", server)
    assert Client().server == server
    assert Client().sessions() == []
    monkeypatch.delenv("OLDEX_SERVER")
    assert Client().server == "127.0.0.1:50051"


def test_security_options_are_checked_as_oldexctl_checks_them(tmp_path, monkeypatch):
    for name in ("OLDEX_TOKEN", "OLDEX_TLS_CA", "OLDEX_TLS_CERT", "OLDEX_TLS_KEY"):
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(ValueError, match="refusing to send a token in plaintext to 10.1.2.3:50051"):
        Client("10.1.2.3:50051", token="oldex_x")
    Client("10.1.2.3:50051", token="oldex_x", allow_insecure=True)  # a trusted network
    Client("127.0.0.1:50051", token="oldex_x")  # loopback
    with pytest.raises(ValueError, match="tls_cert without tls_ca"):
        Client(tls_cert="c.pem", tls_key="k.pem")
    with pytest.raises(ValueError, match="needs both tls_cert and tls_key"):
        Client(tls_ca="ca.pem", tls_cert="c.pem")
    empty = tmp_path / "token"
    empty.write_text("\n")
    with pytest.raises(ValueError, match="is empty"):
        Client(token_file=str(empty))
    monkeypatch.setenv("OLDEX_TOKEN", "oldex_y\n")
    with pytest.raises(ValueError, match="plaintext"):
        Client("server.example:50051")  # the environment's token counts too
    with pytest.raises(ValueError, match="every joint needs the same number of frames"):
        sequence("w", "r", 1, {"theta2": [1.0, 2.0], "theta3": [1.0]})


def test_a_call_to_the_server_that_does_not_serve_the_session_follows_it_once(tmp_path,
                                                                             postgres):
    from conftest import start_server, stop_server

    a, at_a = start_server(tmp_path, "a", "--store", postgres)
    b, at_b = start_server(tmp_path, "b", "--store", postgres)
    try:
        Client(at_a, timeout=20).create_session("owned", rule="paper")
        Client(at_a, timeout=20).train("owned", iteration("r1", 1), end_iteration=1)
        via_b = Client(at_b, timeout=20)
        answer = via_b.classify("owned", performance("waving", "r1", 0, 0.05, label=""))
        assert answer.label == "waving"  # b named a as the owner; the client went there
        assert via_b.session("owned").iterations_ended == 1
        with pytest.raises(ServerError) as streamed:  # a stream names the owner instead
            list(via_b.stream_train("owned", [(iteration("r1", 100), 0)]))
        assert streamed.value.code == grpc.StatusCode.FAILED_PRECONDITION
        assert streamed.value.owner == at_a
    finally:
        stop_server(b)
        stop_server(a)
