"""The web console (oldex-web) in a real browser: Debian's headless Chromium driven by
Selenium, against a real oldex-server (with tokens), two virtual robots and the gateway, all
real processes on loopback.

From the page it starts a chain of four repetitions in which r2 loses its elbow, waits for the
configuration event on the timeline, opens a context's tree, checks the robot table, restarts
the server and sees the page say it lost and regained it.  Then it measures, on a session of
100 contexts and 2,000 events, the first render, how soon an event reaches the page
and what the gateway adds to a proxied call; the figures go to artifacts/figures.json and are
printed (they are benchmarks, docs/web.md; not asserted).  Screenshots are kept in
artifacts/.  A JavaScript error or a console error the page logged fails the test; failed
resource loads (a 502 while the server is down) are the page's to handle and only listed."""

import itertools
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time
import urllib.request

import grpc
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "testing"))
import processes  # noqa: E402  (tests/testing/processes.py)

from oldex.v1 import admin_pb2, admin_pb2_grpc, learner_pb2, learner_pb2_grpc  # noqa: E402
from oldex.v1 import context_pb2, sequence_pb2  # noqa: E402

ARTIFACTS = pathlib.Path(os.environ.get("OLDEX_ARTIFACTS", "artifacts"))
FIGURES = {}


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for need in ("/usr/bin/chromium", "/usr/bin/chromedriver"):
        if not os.path.exists(need):
            pytest.fail(f"{need} is missing: apt-get install chromium chromium-driver "
                        "(deploy/install-deps.sh)")
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1280,860"):
        options.add_argument(a)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


class System:
    """The processes of one run and what the tests need of them."""

    def __init__(self, base):
        self.base = base
        self.data = base / "var"
        self.logs = []
        self.procs = {}
        self.start_server("127.0.0.1:0")
        self.admin_token = (self.data / "admin.token").read_text().strip()
        self.env = {**os.environ, "OLDEX_TOKEN": self.admin_token, "OLDEX_SERVER": self.address}
        ctl = processes.binary("OLDEXCTL")
        subprocess.run([ctl, "create", "demo"], env=self.env, check=True, timeout=30,
                       capture_output=True)
        reader = base / "reader.token"
        subprocess.run([ctl, "token", "create", "--role", "reader", "--description", "web",
                        "--out", str(reader)], env=self.env, check=True, timeout=30,
                       capture_output=True)
        for r in ("r1", "r2"):
            log = open(base / f"{r}.log", "w")
            self.logs.append(log)
            self.procs[r] = subprocess.Popen(
                [processes.binary("OLDEX_ROBOTD_BIN"), "run", "--virtual", "--robot-id", r, "--session",
                 "demo", "--server", self.address, "--time-scale", "8"],
                env=self.env, stdout=log, stderr=log)
        web_log = open(base / "web.log", "w")
        self.logs.append(web_log)
        self.procs["web"], self.url = processes.start_listening(
            [processes.binary("OLDEX_WEB_BIN"), "--listen", "127.0.0.1:0", "--server", self.address,
             "--token-file", str(reader)],
            env={k: v for k, v in os.environ.items() if k != "OLDEX_TOKEN"}, stderr=web_log)
        self.channel = grpc.insecure_channel(self.address)
        self.metadata = [("authorization", f"Bearer {self.admin_token}")]
        self.driver = browser()
        self.console = []  # every browser log entry, for the artifacts

    def start_server(self, listen):
        log = open(self.base / "server.log", "a")
        self.logs.append(log)
        self.procs["server"], self.address = processes.start_listening(
            [processes.binary("OLDEX_SERVER_BIN"), "--listen", listen, "--data-dir", str(self.data),
             "--auth"], stderr=log)

    def wait(self, what, condition, within=60):
        from selenium.common.exceptions import StaleElementReferenceException
        from selenium.webdriver.support.ui import WebDriverWait

        try:
            return WebDriverWait(self.driver, within, poll_frequency=0.05,
                                 ignored_exceptions=[StaleElementReferenceException]).until(
                lambda d: condition())
        except Exception:
            self.shot("failed-" + what.replace(" ", "-"))
            raise AssertionError(f"the page did not show {what} within {within} s")

    def js(self, script, *args):
        return self.driver.execute_script(script, *args)

    def find(self, css):
        return self.driver.find_element("css selector", css)

    def act(self, css, action):
        """`action` on the element `css` names, found again if the live page redrew it."""
        from selenium.common.exceptions import StaleElementReferenceException

        for attempt in range(10):
            try:
                return action(self.find(css))
            except StaleElementReferenceException:
                if attempt == 9:
                    raise
                time.sleep(0.1)

    def shot(self, name):
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        self.driver.save_screenshot(str(ARTIFACTS / f"console-{name}.png"))

    def tab(self, name):
        self.find(f"[role=tab][data-tab={name}]").click()

    def drain_console(self):
        entries = self.driver.get_log("browser")
        self.console.extend(entries)
        return entries

    def close(self):
        try:
            self.drain_console()
            ARTIFACTS.mkdir(parents=True, exist_ok=True)
            (ARTIFACTS / "browser-console.json").write_text(json.dumps(self.console, indent=1))
        finally:
            self.driver.quit()
            for p in self.procs.values():
                processes.stop(p)
            for log in self.logs:
                log.close()


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    s = System(tmp_path_factory.mktemp("console"))
    try:
        yield s
    finally:
        s.close()


@pytest.fixture(autouse=True)
def no_console_errors(system):
    """Each test ends with no JavaScript error and no console error in the page."""
    yield
    bad = [e for e in system.drain_console()
           if e["level"] == "SEVERE" and e.get("source") in ("javascript", "console-api")]
    assert not bad, f"the page logged errors: {bad}"


def test_the_page_lists_the_session_and_is_read_only_without_a_token(system):
    system.driver.get(system.url + "/#demo")
    system.wait("the session", lambda: system.js("return window.oldexConsole.ready"))
    assert "demo" in system.find("#sessions").text
    system.tab("chain")
    assert not system.find("#chain-start").is_enabled()
    assert "read-only" in system.find("#chain-note").text
    # The gateway itself refuses a write without a token, whatever the page does.
    req = urllib.request.Request(system.url + "/api/sessions/demo/chain/stop", method="POST",
                                 data=b"")
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(req, timeout=10)
    assert refused.value.code == 401
    assert json.load(refused.value)["code"] == "UNAUTHENTICATED"


def test_a_chain_started_from_the_page_shows_the_elbow_loss_on_the_timeline(system):
    system.find("#token").send_keys(system.admin_token)
    system.tab("chain")
    system.wait("the robots r1 and r2",
                lambda: set(system.find("#chain-robots").get_attribute("value").split(","))
                == {"r1", "r2"}, within=30)
    reps = system.find("#chain-reps")
    reps.clear()
    reps.send_keys("4")
    system.find("#chain-damage").send_keys("r2:theta3@3")
    system.find("#chain-start").click()
    system.wait("the chain starting", lambda: system.find("#chain-note").text == "chain started")
    system.wait("the chain running",
                lambda: system.js("return document.querySelector('#chain-state')?.dataset.state")
                in ("running", "done"))
    system.tab("timeline")
    system.wait("the configuration event",
                lambda: system.js("return document.querySelectorAll("
                                  "'#events tr[data-kind=configuration]').length") > 0,
                within=180)
    row = system.act("#events tr[data-kind=configuration]", lambda e: e.text)
    assert "lost theta3_01…15" in row, row
    system.wait("the configuration context's band",
                lambda: system.js("return document.querySelectorAll('#timeline .band').length")
                >= 2)
    system.shot("timeline")
    system.tab("chain")
    system.wait("the chain done",
                lambda: system.js("return document.querySelector('#chain-state')?.dataset.state")
                == "done", within=180)
    system.wait("the error plot of four repetitions",
                lambda: system.js("return document.querySelectorAll('#chain-plot circle').length")
                == 4)
    system.shot("chain")


def test_a_context_opens_its_tree_with_what_changed_against_its_parent(system):
    system.tab("timeline")
    system.act("#timeline .band[data-context='1'] rect", lambda e: e.click())
    system.wait("the tree of context 1",
                lambda: system.js("const i = document.querySelector('.tree img');"
                                  "return i && i.complete && i.naturalWidth > 0"), within=30)
    src = system.find(".tree img").get_attribute("src")
    assert src.endswith("/contexts/1/tree.svg?against=0"), src
    assert "red: tested here, not in context 0" in system.find(".tree").text
    svg = urllib.request.urlopen(src, timeout=30).read().decode()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    # Side by side: the two trees and what each tests that the other does not.
    system.act("#cmp-a", lambda e: e.send_keys("context 0"))
    system.act("#cmp-b", lambda e: e.send_keys("context 1"))
    system.find("#cmp-go").click()
    system.wait("two trees side by side",
                lambda: system.js("const i = [...document.querySelectorAll('.trees .tree img')];"
                                  "return i.length == 2 && i.every(x => x.complete && "
                                  "x.naturalWidth > 0)"), within=30)
    system.shot("tree")


def test_the_robot_table_shows_both_robots_and_the_elbow_r2_lost(system):
    system.tab("robots")
    system.wait("r2's damage",
                lambda: "theta3" in system.js(
                    "return document.querySelector('#robots tr[data-robot=r2] .damage')"
                    "?.textContent || ''"), within=30)
    rows = system.js("return Object.fromEntries([...document.querySelectorAll("
                     "'#robots tbody tr')].map(r => [r.dataset.robot, r.innerText]))")
    assert set(rows) == {"r1", "r2"}, rows
    assert "virtual" in rows["r1"] and "none" in rows["r1"]
    assert "lost theta3" in rows["r2"]
    system.shot("robots")


def test_an_uploaded_csv_is_classified_row_by_row(system):
    fresh = system.base / "fresh.csv"
    subprocess.run([processes.binary("OLDEXCTL"), "simulate", "--seed", "99", "--repetitions", "1",
                    "--instances", "1", "--out", str(fresh)], check=True, timeout=60,
                   capture_output=True)
    rows = len(fresh.read_text().strip().splitlines()) - 1
    system.tab("classify")
    system.find("#classify-file").send_keys(str(fresh))  # the file picker, as a user would
    system.wait("the uploaded file in the text box",
                lambda: system.find("#classify-text").get_attribute("value").startswith(
                    fresh.read_text().splitlines()[0]))
    system.find("#classify-go").click()
    system.wait("a row per sequence",
                lambda: len(system.driver.find_elements("css selector", "#classified tbody tr"))
                == rows)
    summary = system.find("#classify-summary").text
    assert f"of {rows} labelled sequences classified as expected" in summary, summary
    first = system.driver.find_elements("css selector", "#classified tbody tr")[0].text.split()
    assert first[0] == "upload:2" and len(first) == 5, first  # row, expected, label, share, context
    system.shot("classify")


def stored_events(system, session):
    admin = admin_pb2_grpc.AdminStub(system.channel)
    return [e.context for e in admin.WatchEvents(admin_pb2.WatchEventsRequest(session=session),
                                                 metadata=system.metadata, timeout=30)]


def test_the_page_recovers_when_the_server_restarts(system):
    system.tab("timeline")
    before = system.js("return window.oldexConsole.reconnects")
    repeated = system.js("return window.oldexConsole.repeatedFrames")
    processes.stop(system.procs["server"])
    system.wait("that the server is unreachable",
                lambda: "unreachable" in system.find("#banner").text, within=30)
    system.shot("server-down")
    for attempt in range(20):  # the port is the old one; a socket may hold it a moment
        try:
            system.start_server(system.address)
            break
        except processes.StartError:
            if attempt == 19:
                raise
            time.sleep(0.5)
    system.wait("that it reconnected",
                lambda: system.js("return window.oldexConsole.reconnects") > before, within=60)
    assert "reconnected" in system.find("#banner").text
    assert system.find("#server-status").text == "server connected"
    stored = stored_events(system, "demo")
    system.wait("the server's events, no more, no fewer",
                lambda: system.find("#event-count").text == f"({len(stored)})")

    # A new event after the restart reaches the page once, on the resumed stream.
    learner = learner_pb2_grpc.LearnerStub(system.channel)
    admin = admin_pb2_grpc.AdminStub(system.channel)
    iteration = admin.GetSession(admin_pb2.GetSessionRequest(session="demo"),
                                 metadata=system.metadata, timeout=30).iterations_ended + 1
    gained = sequence_pb2.JointSequence(
        robot_id="test", sequence_id=1, label="waving", joint_names=["theta2", "theta4"],
        frames=[sequence_pb2.Frame(positions_deg=[40.0 + f, 10.0]) for f in range(15)])
    answer = learner.Train(learner_pb2.TrainRequest(session="demo", sequences=[gained],
                                                    end_iteration=iteration),
                           metadata=system.metadata, timeout=30)
    assert [e.kind for e in answer.events] == [context_pb2.EVENT_KIND_CONFIGURATION]
    system.wait("the event of the new joint",
                lambda: system.find("#event-count").text == f"({len(stored) + 1})")
    assert system.js("return window.oldexConsole.repeatedFrames") == repeated
    newest = system.act("#events tbody tr", lambda e: e.text)
    assert newest.startswith(f"{iteration} configuration") and "gained theta4_01…15" in newest
    system.shot("reconnected")


def big_session(system, name):
    """A session of 100 contexts (joint subsets) and 2,000 events (configuration changes)."""
    learner = learner_pb2_grpc.LearnerStub(system.channel)
    learner.CreateSession(learner_pb2.CreateSessionRequest(
        name=name, config=learner_pb2.SessionConfig(frames_per_sequence=2)),
        metadata=system.metadata, timeout=30)
    joints = [f"j{i}" for i in range(1, 8)]
    configs = [c for r in range(1, 8) for c in itertools.combinations(joints, r)][:100]
    sequence_id = itertools.count(1)

    def train(iteration, config):
        seqs = [sequence_pb2.JointSequence(
            robot_id="gen", sequence_id=next(sequence_id), label=label, joint_names=config,
            frames=[sequence_pb2.Frame(positions_deg=[10.0 * k + f + j for j in range(len(config))])
                    for f in range(2)]) for k, label in enumerate("ab")]
        return learner.Train(learner_pb2.TrainRequest(session=name, sequences=seqs,
                                                      end_iteration=iteration),
                             metadata=system.metadata, timeout=30)

    for it in range(1, 2001):
        train(it, configs[(it - 1) % 100] if it <= 100 else configs[(it * 37) % 100])
    return train, configs


def test_a_large_session_renders_and_events_reach_the_page_quickly(system):
    train, configs = big_session(system, "big")
    admin = admin_pb2_grpc.AdminStub(system.channel)
    session = admin.GetSession(admin_pb2.GetSessionRequest(session="big"),
                               metadata=system.metadata, timeout=30)
    assert (session.contexts, session.iterations_ended) == (100, 2000)
    renders = []
    for _ in range(3):
        system.driver.get(system.url + "/#big")
        system.wait("the large session", lambda: system.js("return window.oldexConsole.ready"))
        renders.append(system.js("return window.oldexConsole.firstRenderMs"))
        assert system.find("#event-count").text == "(2000)"
        assert system.js("return document.querySelectorAll('#timeline .band').length") == 100
    system.shot("large-session")
    FIGURES["first_render_ms_100_contexts_2000_events"] = renders

    # An event's way to the page, from before the training call that causes it (so the figure
    # is an upper bound: training and the commit are in it).
    latencies = []
    for it in range(2001, 2021):
        expected = len(system.js("return window.oldexConsole.eventArrivals"))
        sent_ms = time.time() * 1000
        answer = train(it, configs[(it * 37 + 11) % 100])
        assert answer.events, "each iteration changes the configuration"
        system.wait("the new event", lambda: len(system.js(
            "return window.oldexConsole.eventArrivals")) > expected, within=30)
        arrival = system.js("return window.oldexConsole.eventArrivals")[expected]
        assert arrival["key"].startswith(f"{it}/")
        latencies.append(arrival["at"] - sent_ms)
    FIGURES["training_call_to_page_ms"] = {"median": statistics.median(latencies),
                                   "max": max(latencies), "n": len(latencies)}


def test_what_the_gateway_adds_to_a_proxied_call(system):
    """The same call straight to the server and through the gateway, interleaved so both see
    the same machine: a small answer (GetSession) and a large one (100 contexts, ~110 KB of
    JSON).  HTTP on one kept-alive connection, as a browser holds one."""
    import http.client

    admin = admin_pb2_grpc.AdminStub(system.channel)
    host = system.url.removeprefix("http://")
    http_connection = http.client.HTTPConnection(host, timeout=30)
    calls = {"session": (admin.GetSession, admin_pb2.GetSessionRequest(session="big"),
                         "/api/sessions/big"),
             "contexts": (admin.ListContexts, admin_pb2.ListContextsRequest(session="big"),
                          "/api/sessions/big/contexts")}
    for name, (method, request, path) in calls.items():
        direct, proxied = [], []
        for _ in range(60):
            t = time.perf_counter()
            method(request, metadata=system.metadata, timeout=30)
            direct.append((time.perf_counter() - t) * 1000)
            t = time.perf_counter()
            http_connection.request("GET", path)
            response = http_connection.getresponse()
            body = response.read()
            proxied.append((time.perf_counter() - t) * 1000)
            assert response.status == 200, body
        FIGURES[f"proxied_{name}_ms"] = {
            "direct_grpc_median": statistics.median(direct),
            "through_gateway_median": statistics.median(proxied),
            "added_median": statistics.median(proxied) - statistics.median(direct),
            "answer_bytes": len(body)}
    assert len(json.loads(body)["contexts"]) == 100
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "figures.json").write_text(json.dumps(FIGURES, indent=1))
    print("\nweb console figures:", json.dumps(FIGURES, indent=1))
