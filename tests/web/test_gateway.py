"""oldex-web as a process, without a browser: its flags and refusals, and HTTP answers that say
what went wrong (real oldex-server and gateway on loopback)."""

import json
import os
import socket
import subprocess
import sys
import urllib.error
import urllib.request

import grpc
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "testing"))
import processes  # noqa: E402  (tests/testing/processes.py)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url, method="GET", data=None, headers=None):
    """(HTTP status, decoded JSON body)."""
    req = urllib.request.Request(url, method=method, data=data, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as e:
        return e.code, json.load(e)


@pytest.fixture
def gateway(tmp_path):
    server, address = processes.start_listening(
        [processes.binary("OLDEX_SERVER_BIN"), "--listen", "127.0.0.1:0", "--data-dir", str(tmp_path)])
    subprocess.run([processes.binary("OLDEXCTL"), "create", "s", "--server", address], check=True,
                   timeout=30, capture_output=True)
    web, url = processes.start_listening(
        [processes.binary("OLDEX_WEB_BIN"), "--listen", "127.0.0.1:0", "--server", address])
    try:
        yield url, server
    finally:
        processes.stop(web)
        processes.stop(server)


def run_web(*flags):
    return subprocess.run([processes.binary("OLDEX_WEB_BIN"), *flags], capture_output=True, text=True,
                          timeout=30)


def test_plain_http_off_loopback_is_refused_before_listening():
    done = run_web("--listen", "0.0.0.0:0", "--server", "127.0.0.1:1")
    assert done.returncode == 2
    assert "refusing plain HTTP on 0.0.0.0:0" in done.stderr
    assert "--tls-listen-cert" in done.stderr


def test_a_bad_listen_address_and_half_a_certificate_are_usage_errors(tmp_path):
    done = run_web("--listen", "127.0.0.1:99999")
    assert done.returncode == 2 and "port in 0-65535" in done.stderr
    cert = tmp_path / "c.pem"
    cert.write_text("x")
    done = run_web("--listen", "127.0.0.1:0", "--tls-listen-cert", str(cert))
    assert done.returncode == 2 and "go together" in done.stderr
    done = run_web("--listen", "127.0.0.1:0", "--tls-listen-cert", str(cert),
                   "--tls-listen-key", str(cert))
    assert done.returncode == 2 and "cannot serve HTTPS with" in done.stderr


def test_a_port_in_use_is_said(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        done = run_web("--listen", f"127.0.0.1:{s.getsockname()[1]}")
    assert done.returncode == 1 and "cannot listen on" in done.stderr


def test_answers_name_what_went_wrong(gateway):
    url, _ = gateway
    status, body = get(url + "/api/sessions/nope")
    assert status == 404 and body["code"] == "NOT_FOUND" and "nope" in body["message"]
    status, body = get(url + "/api/sessions/s/diff?a=x&b=1")
    assert status == 400 and "?a=x: not a whole number" in body["message"]
    status, body = get(url + "/api/sessions/s/diff?a=0")
    assert status == 400 and "give ?a=CONTEXT&b=CONTEXT" in body["message"]
    status, body = get(url + "/api/sessions/s/chain", method="POST", data=b"{not json",
                       headers={"Authorization": "Bearer t"})
    assert status == 400 and "StartChainRequest" in body["message"]
    status, body = get(url + "/api/sessions/s/classify", method="POST", data=b"a,b\n1,2\n")
    assert status == 400 and "no <joint>_<NN> columns" in body["message"]
    status, body = get(url + "/api/sessions/s/classify?context=1&choice=best", method="POST",
                       data=b"theta2_01\n1\n")
    assert status == 400 and "not both" in body["message"]
    status, body = get(url + "/nothing.js")
    assert status == 404


def test_the_status_says_when_the_server_is_gone(gateway):
    url, server = gateway
    status, body = get(url + "/api/status")
    assert status == 200 and body["connected"] is True and body["version"].startswith("oldex-web")
    processes.stop(server)
    status, body = get(url + "/api/status")
    assert status == 200 and body["connected"] is False and "UNAVAILABLE" in body["message"]
    status, body = get(url + "/api/sessions")
    assert status == 502 and body["code"] == "UNAVAILABLE"


def test_the_event_stream_says_the_server_is_unreachable_and_keeps_the_connection(tmp_path):
    port = free_port()
    web, url = processes.start_listening(
        [processes.binary("OLDEX_WEB_BIN"), "--listen", "127.0.0.1:0", "--server", f"127.0.0.1:{port}"])
    try:
        with urllib.request.urlopen(url + "/api/sessions/s/watch", timeout=30) as r:
            assert r.status == 200
            assert r.headers["Content-Type"].startswith("text/event-stream")
            lines = []
            while not any(line.startswith("data: ") for line in lines):
                lines.append(r.readline().decode().rstrip("\n"))
            assert lines[0] == "retry: 1000"
            assert "event: status" in lines
            status = json.loads(next(line for line in lines if line.startswith("data: "))[6:])
            assert status["connected"] is False and "UNAVAILABLE" in status["message"]
            # SIGTERM with the stream still open: the gateway ends it and exits 0.
            assert processes.stop(web, within=10) == 0
    finally:
        processes.stop(web)


def test_a_write_follows_a_redirect_with_the_pasted_token_never_the_gateways(tmp_path, postgres):
    """Two servers on one PostgreSQL with tokens; the gateway dials the one that does not serve
    the session and reads with a reader token.  A chain started with the pasted admin token is
    redirected to the owner and refused there for its robot (so the owner saw the admin token);
    a pasted reader token is refused for its role (so the gateway's token was not lent)."""
    server = processes.binary("OLDEX_SERVER_BIN")

    def start(name):
        (tmp_path / name).mkdir()  # for the admin token; the store is PostgreSQL
        log = open(tmp_path / f"{name}.log", "w")
        return processes.start_listening([server, "--listen", "127.0.0.1:0", "--data-dir",
                                          str(tmp_path / name), "--store", postgres, "--auth"],
                                         stderr=log)

    a, at_a = start("a")
    b = web = None
    try:
        admin_token = (tmp_path / "a" / "admin.token").read_text().strip()
        env = {**os.environ, "OLDEX_TOKEN": admin_token}
        ctl = processes.binary("OLDEXCTL")
        subprocess.run([ctl, "create", "owned", "--server", at_a], env=env, check=True,
                       timeout=30, capture_output=True)
        reader = tmp_path / "reader.token"
        subprocess.run([ctl, "token", "create", "--role", "reader", "--out", str(reader),
                        "--server", at_a], env=env, check=True, timeout=30, capture_output=True)
        b, at_b = start("b")  # after the tokens: it loads them at start
        web, url = processes.start_listening(
            [processes.binary("OLDEX_WEB_BIN"), "--listen", "127.0.0.1:0", "--server", at_b,
             "--token-file", str(reader)])
        # The premise: b answers a chain's start on "owned" with a redirect to a.
        from oldex.v1 import admin_pb2, admin_pb2_grpc

        with pytest.raises(grpc.RpcError) as direct:
            admin_pb2_grpc.AdminStub(grpc.insecure_channel(at_b)).StartChain(
                admin_pb2.StartChainRequest(session="owned", robots=["r9"]), timeout=30,
                metadata=[("authorization", f"Bearer {admin_token}")])
        assert direct.value.code() == grpc.StatusCode.FAILED_PRECONDITION
        assert ("oldex-owner", at_a) in direct.value.trailing_metadata()

        status, body = get(url + "/api/sessions/owned/contexts")  # a read, redirected
        assert status == 200 and body == {"contexts": []}, body
        start = json.dumps({"robots": ["r9"]}).encode()
        status, body = get(url + "/api/sessions/owned/chain", method="POST", data=start,
                           headers={"Authorization": f"Bearer {admin_token}"})
        assert (status, body["code"]) == (409, "FAILED_PRECONDITION"), body
        assert "robot 'r9' is not connected" in body["message"]
        status, body = get(url + "/api/sessions/owned/chain", method="POST", data=start,
                           headers={"Authorization": f"Bearer {reader.read_text().strip()}"})
        assert (status, body["code"]) == (403, "PERMISSION_DENIED"), body
        status, body = get(url + "/api/sessions/owned/chain", method="POST", data=start)
        assert (status, body["code"]) == (401, "UNAUTHENTICATED"), body
    finally:
        for p in (web, b, a):
            if p:
                processes.stop(p)


def test_it_serves_https_with_a_certificate(tmp_path):
    import http.client
    import ssl

    certs = tmp_path / "tls"
    script = os.path.join(os.path.dirname(__file__), "..", "..", "deploy", "tls", "make-certs.sh")
    subprocess.run(["bash", script, str(certs), "127.0.0.1"], check=True, timeout=120,
                   capture_output=True)
    web, url = processes.start_listening(
        [processes.binary("OLDEX_WEB_BIN"), "--listen", "127.0.0.1:0", "--server", "127.0.0.1:1",
         "--tls-listen-cert", str(certs / "server.pem"), "--tls-listen-key",
         str(certs / "server.key")])
    try:
        assert url.startswith("https://127.0.0.1:")
        trusted = ssl.create_default_context(cafile=str(certs / "ca.pem"))
        with urllib.request.urlopen(url + "/index.html", context=trusted, timeout=30) as r:
            assert r.status == 200 and b"<title>oldex console</title>" in r.read()
        # Plain HTTP on the TLS port gets no answer.
        with pytest.raises((urllib.error.URLError, ConnectionError, http.client.HTTPException)):
            urllib.request.urlopen(url.replace("https://", "http://") + "/index.html", timeout=10)
    finally:
        processes.stop(web)
