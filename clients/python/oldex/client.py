"""Client: the oldex classification server from Python (docs/python.md, "The server").

    from oldex import Client, sequence

    with Client() as c:                      # $OLDEX_SERVER, else 127.0.0.1:50051
        c.create_session("lab", rule="evidence")
        c.train("lab", [sequence("waving", "r1", 1, {"theta2": [...], "theta3": [...]})],
                end_iteration=1)
        answer = c.classify("lab", sequence("", "r1", 0, {...}))

Calls return the API's protobuf messages (``oldex.v1``).  A call the server refuses or
cannot answer raises ``ServerError`` with the gRPC status and the server's message; a server
that serves the session elsewhere (several servers on one store) is followed once.
"""

import math
import os
import time

import grpc
from google.protobuf import json_format

from .v1 import (admin_pb2, admin_pb2_grpc, context_pb2, learner_pb2, learner_pb2_grpc,
                 sequence_pb2)

DEFAULT_SERVER = "127.0.0.1:50051"
_OWNER = "oldex-owner"  # trailing metadata naming the server that serves a session
_SESSION = "oldex-session"  # request metadata a proxy routes on (docs/server.md, "Routing")
# A connection that dies silently under a call is found within about five minutes, so a
# stream without a deadline never waits for ever.  (Five minutes is the least interval gRPC
# servers accept pings at by default; more often, the server ends the connection.)
_CHANNEL_OPTIONS = [("grpc.keepalive_time_ms", 300_000), ("grpc.keepalive_timeout_ms", 20_000)]


class ServerError(Exception):
    """A call that failed: ``code`` is the grpc.StatusCode, ``details`` the server's (or
    gRPC's) message, ``server`` the address called, ``owner`` the server that serves the
    session when the one called does not (or None)."""

    def __init__(self, server, method, code, details, owner=None):
        self.server, self.method, self.code, self.details = server, method, code, details
        self.owner = owner
        if code == grpc.StatusCode.UNAVAILABLE:
            what = f"cannot reach oldex-server at {server}"
        elif code == grpc.StatusCode.DEADLINE_EXCEEDED:
            what = f"oldex-server at {server} did not answer {method} in time"
        else:
            what = f"oldex-server at {server} refused {method} ({code.name})"
        super().__init__(f"{what}: {details}")

    @property
    def unreachable(self):
        """The server could not be reached or did not answer in time (oldexctl's exit 3)."""
        return self.code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED)


def sequence(label, robot, sequence_id, joints, iteration=0):
    """A JointSequence from {joint: [angle per frame]} (degrees; NaN or None: missing)."""
    names = list(joints)
    lengths = {len(v) for v in joints.values()}
    if len(lengths) > 1:
        raise ValueError(f"every joint needs the same number of frames; got "
                         f"{ {j: len(v) for j, v in joints.items()} }")
    frames = lengths.pop() if lengths else 0
    s = sequence_pb2.JointSequence(robot_id=robot, sequence_id=sequence_id, label=label,
                                   joint_names=names, iteration=iteration)
    for f in range(frames):
        s.frames.add(positions_deg=[math.nan if joints[j][f] is None else float(joints[j][f])
                                    for j in names])
    return s


_RULES = {"evidence": context_pb2.RULE_EVIDENCE, "paper": context_pb2.RULE_PAPER}
_METRICS = {"ks": context_pb2.METRIC_KS, "gain": context_pb2.METRIC_GAIN,
            "gain-ratio": context_pb2.METRIC_GAIN_RATIO}
_COMPARE = {"set": context_pb2.COMPARE_MODE_ATTRIBUTE_SET,
            "position": context_pb2.COMPARE_MODE_BY_POSITION}


class Client:
    """A connection to oldex-server.

    The options follow oldexctl's flags and their environment variables:

    - server: HOST:PORT (default $OLDEX_SERVER, else 127.0.0.1:50051);
    - tls_ca: the PEM CA of the server's certificate, for TLS (default $OLDEX_TLS_CA);
      tls_cert and tls_key: a client certificate, for mutual TLS ($OLDEX_TLS_CERT,
      $OLDEX_TLS_KEY);
    - token, or token_file (default $OLDEX_TOKEN): sent as "authorization: Bearer TOKEN".
      A token is not sent in plaintext off loopback unless allow_insecure=True;
    - timeout: seconds per unary call, a redirect included.
    """

    def __init__(self, server=None, *, tls_ca=None, tls_cert=None, tls_key=None, token=None,
                 token_file=None, timeout=10.0, allow_insecure=False):
        self.server = server or os.environ.get("OLDEX_SERVER") or DEFAULT_SERVER
        self.timeout = timeout
        tls_ca = tls_ca or os.environ.get("OLDEX_TLS_CA") or None
        tls_cert = tls_cert or os.environ.get("OLDEX_TLS_CERT") or None
        tls_key = tls_key or os.environ.get("OLDEX_TLS_KEY") or None
        if token is None and token_file:
            with open(token_file, encoding="utf-8") as f:
                token = f.read().strip()
            if not token:
                raise ValueError(f"token file {token_file} is empty")
        if token is None:
            token = (os.environ.get("OLDEX_TOKEN") or "").strip() or None
        if (tls_cert is None) != (tls_key is None):
            raise ValueError("a client certificate needs both tls_cert and tls_key (only one "
                             "was given)")
        if tls_cert and not tls_ca:
            raise ValueError("tls_cert without tls_ca: give the CA that signed the server's "
                             "certificate")
        if token and not tls_ca and not allow_insecure and not _loopback(self.server):
            raise ValueError(f"refusing to send a token in plaintext to {self.server}: give "
                             "tls_ca (TLS), or allow_insecure=True if the network is trusted")
        self._credentials = None
        if tls_ca:
            self._credentials = grpc.ssl_channel_credentials(
                root_certificates=_read(tls_ca), private_key=_read(tls_key) if tls_key else None,
                certificate_chain=_read(tls_cert) if tls_cert else None)
        self._token = (("authorization", "Bearer " + token),) if token else ()
        self._channels = {}

    # ---- sessions -------------------------------------------------------------------------

    def create_session(self, name, *, rule=None, confidence=None, library_size=None,
                       metric=None, compare=None, compare_depth=None, warmup=None,
                       missing_patience=None, prune=False, frames=0, joints=()):
        """Creates a session; unset options take the server's defaults (docs/oldex.md)."""
        o = context_pb2.OldexOptions()
        if rule is not None:
            o.rule = _choose("rule", rule, _RULES)
        if metric is not None:
            o.metric = _choose("metric", metric, _METRICS)
        if compare is not None:
            o.compare = _choose("compare", compare, _COMPARE)
        for field, value in (("confidence", confidence), ("library_size", library_size),
                             ("compare_depth", compare_depth), ("warmup_iterations", warmup),
                             ("missing_patience", missing_patience)):
            if value is not None:
                setattr(o, field, value)
        config = learner_pb2.SessionConfig(frames_per_sequence=frames, joint_names=list(joints),
                                           oldex=o, prune=prune)
        return self._call("Learner", "CreateSession",
                          learner_pb2.CreateSessionRequest(name=name, config=config), name)

    def sessions(self):
        return list(self._call("Admin", "ListSessions", admin_pb2.ListSessionsRequest()).sessions)

    def session(self, name):
        return self._call("Admin", "GetSession", admin_pb2.GetSessionRequest(session=name), name)

    def delete_session(self, name):
        self._call("Admin", "DeleteSession", admin_pb2.DeleteSessionRequest(session=name), name)

    def export_session(self, name):
        return self._call("Admin", "ExportSession", admin_pb2.ExportSessionRequest(session=name),
                          name)

    def import_session(self, export, rename_to=""):
        return self._call("Admin", "ImportSession",
                          admin_pb2.ImportSessionRequest(export=export, rename_to=rename_to),
                          rename_to or export.name)

    # ---- learning and classifying ---------------------------------------------------------

    def train(self, session, sequences, end_iteration=0, request_id=0):
        """One Train call: the sequences, then (end_iteration > 0) that iteration's end.
        Returns the TrainResponse (accepted, duplicates, iterations_ended, events)."""
        request = learner_pb2.TrainRequest(session=session, sequences=list(sequences),
                                           end_iteration=end_iteration, request_id=request_id)
        return self._call("Learner", "Train", request, session)

    def stream_train(self, session, requests, timeout=None):
        """StreamTrain: sends each request (TrainRequest messages, or (sequences,
        end_iteration) pairs, numbered 1, 2, …) and yields each acknowledgement as it arrives.
        A request is trained and stored when it is acknowledged.  `timeout` is the whole
        stream's deadline in seconds (default none: a robot's stream lasts; keepalives find a
        dead connection).  Streams do not follow a redirect: the ServerError's ``owner``
        names the server to use."""
        def messages():
            for n, r in enumerate(requests, start=1):
                if isinstance(r, learner_pb2.TrainRequest):
                    yield r
                else:
                    batch, end = r
                    yield learner_pb2.TrainRequest(session=session, sequences=list(batch),
                                                   end_iteration=end, request_id=n)
        failed = []

        def checked():
            try:
                yield from messages()
            except Exception as e:  # the caller's iterable: its own error, not the server's
                failed.append(e)
                raise

        stub = learner_pb2_grpc.LearnerStub(self._channel(self.server))
        call = stub.StreamTrain(checked(), metadata=self._metadata(session), timeout=timeout)
        try:
            yield from call
        except grpc.RpcError as e:
            if failed:
                raise failed[0]
            raise ServerError(self.server, "StreamTrain", e.code(), e.details(),
                              _owner(e)) from None
        finally:
            call.cancel()  # the caller stopped early: end the stream

    def classify(self, session, seq, context=None, best=False):
        """Classify a sequence by the context serving its configuration, by `context`, or
        (best=True) by the stored context most confident about it.  ClassifyResponse."""
        request = learner_pb2.ClassifyRequest(session=session, sequence=seq)
        if context is not None:
            request.context = context
        if best:
            request.choice = learner_pb2.CONTEXT_CHOICE_BEST
        return self._call("Learner", "Classify", request, session)

    # ---- what the server found ------------------------------------------------------------

    def contexts(self, session):
        return list(self._call("Admin", "ListContexts",
                               admin_pb2.ListContextsRequest(session=session), session).contexts)

    def tree(self, session, context=None, format="text"):
        """A context's tree (the current one when context is None): "text", "dot" or
        "proto" (an oldex.v1.Tree message)."""
        formats = {"text": admin_pb2.TREE_FORMAT_TEXT, "dot": admin_pb2.TREE_FORMAT_DOT,
                   "proto": admin_pb2.TREE_FORMAT_PROTO}
        request = admin_pb2.GetTreeRequest(session=session, format=_choose("format", format,
                                                                           formats))
        if context is not None:
            request.context = context
        answer = self._call("Admin", "GetTree", request, session)
        return answer.tree if format == "proto" else answer.text

    def events(self, session, follow=False, from_iteration=0, timeout=None):
        """The session's events (SessionEvent messages), stored ones first; with follow=True
        new ones as they happen, until the caller stops iterating or `timeout` seconds pass."""
        stub = admin_pb2_grpc.AdminStub(self._channel(self.server))
        call = stub.WatchEvents(admin_pb2.WatchEventsRequest(
            session=session, from_iteration=from_iteration, follow=follow),
            metadata=self._metadata(session),
            timeout=timeout if follow else (timeout or self.timeout))
        try:
            yield from call
        except grpc.RpcError as e:
            if e.code() == grpc.StatusCode.DEADLINE_EXCEEDED and follow:
                return  # the caller's time is up
            raise ServerError(self.server, "WatchEvents", e.code(), e.details(),
                              _owner(e)) from None
        finally:
            call.cancel()

    @staticmethod
    def to_dict(message):
        """A message as a dict in protobuf's JSON mapping, field names as oldexctl prints."""
        return json_format.MessageToDict(message, preserving_proto_field_name=True,
                                         including_default_value_fields=True)

    # ---- plumbing -------------------------------------------------------------------------

    def close(self):
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _channel(self, address):
        if address not in self._channels:
            self._channels[address] = (
                grpc.secure_channel(address, self._credentials, options=_CHANNEL_OPTIONS)
                if self._credentials else grpc.insecure_channel(address, options=_CHANNEL_OPTIONS))
        return self._channels[address]

    def _metadata(self, session=None):
        return self._token + (((_SESSION, session),) if session else ())

    def _call(self, service, method, request, session=None):
        """One unary call; a FAILED_PRECONDITION naming the session's owner is followed once,
        within the same deadline."""
        stubs = {"Learner": learner_pb2_grpc.LearnerStub, "Admin": admin_pb2_grpc.AdminStub}
        address, deadline = self.server, time.monotonic() + self.timeout
        for attempt in (1, 2):
            rpc = getattr(stubs[service](self._channel(address)), method)
            try:
                return rpc(request, timeout=max(deadline - time.monotonic(), 0.001),
                           metadata=self._metadata(session))
            except grpc.RpcError as e:
                owner = _owner(e)
                if (attempt == 1 and owner and owner != address and
                        e.code() == grpc.StatusCode.FAILED_PRECONDITION):
                    address = owner  # the server that serves the session
                    continue
                raise ServerError(address, method, e.code(), e.details(), owner) from None
        raise AssertionError("unreachable")


def _loopback(address):
    host = address.rsplit(":", 1)[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.") or address.startswith("unix:")


def _owner(error):
    """The server a redirect names (trailing metadata oldex-owner), or None."""
    try:
        return dict(error.trailing_metadata() or ()).get(_OWNER)
    except AttributeError:  # an error raised before the call had metadata
        return None


def _choose(what, value, allowed):
    if value not in allowed:
        raise ValueError(f"{what}={value!r}: use one of {sorted(allowed)}")
    return allowed[value]


def _read(path):
    with open(path, "rb") as f:
        return f.read()
