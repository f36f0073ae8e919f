#!/usr/bin/python3
"""A small oldex client in Python: any gRPC client can use the server.

Creates a session, streams one iteration of sequences for two behaviours (StreamTrain),
then classifies a new sequence and prints the answer.  Stubs come from the repository's
protos, generated at build time (never committed) by the target oldex_python_stubs, which the
default build makes (`ninja -C build oldex_python_stubs` for just them):

    PYTHONPATH=build/clients/python/pkg /usr/bin/python3 clients/python/examples/oldex_example.py \
        --server 127.0.0.1:50051 --session demo

The server is --server, else $OLDEX_SERVER, else 127.0.0.1:50051 (as for oldexctl).  Exit codes
as oldexctl's: 0 done, 1 refused (or a wrong answer), 3 the server cannot be reached.

With TLS (docs/security.md) add --tls-ca ca.pem (and --tls-cert/--tls-key for mutual TLS);
with a server that requires tokens, --token-file FILE or OLDEX_TOKEN.
"""

import argparse
import math
import os
import sys

import grpc

from oldex.v1 import context_pb2, learner_pb2, learner_pb2_grpc, sequence_pb2

FRAMES = 15
JOINTS = ["theta2", "theta3"]


def behaviour(name, robot, sequence_id, phase):
    """A 15-frame two-joint sequence: 'waving' swings twice, 'cheer' once, higher."""
    cycles, base = (2, 40.0) if name == "waving" else (1, 120.0)
    s = sequence_pb2.JointSequence(robot_id=robot, sequence_id=sequence_id, label=name,
                                   joint_names=JOINTS, iteration=1)
    for f in range(FRAMES):
        swing = 30.0 * math.sin(2 * math.pi * cycles * f / FRAMES + phase)
        s.frames.add(positions_deg=[base + swing, 90.0 + swing / 2])
    return s


def read(path):
    with open(path, "rb") as f:
        return f.read()


class BearerToken(grpc.UnaryUnaryClientInterceptor, grpc.StreamStreamClientInterceptor):
    """Adds "authorization: Bearer TOKEN" to every call (also on loopback plaintext, where
    gRPC's call credentials would not be sent)."""

    def __init__(self, token):
        self.metadata = ("authorization", "Bearer " + token)

    def _with_token(self, details):
        return details._replace(metadata=list(details.metadata or []) + [self.metadata])

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._with_token(details), request)

    def intercept_stream_stream(self, continuation, details, requests):
        return continuation(self._with_token(details), requests)


def open_channel(args):
    """A channel as the flags say: plaintext, TLS or mutual TLS, with a token if given."""
    if args.tls_ca:
        credentials = grpc.ssl_channel_credentials(
            root_certificates=read(args.tls_ca),
            private_key=read(args.tls_key) if args.tls_key else None,
            certificate_chain=read(args.tls_cert) if args.tls_cert else None)
        channel = grpc.secure_channel(args.server, credentials)
    else:
        channel = grpc.insecure_channel(args.server)
    token = read(args.token_file).decode().strip() if args.token_file else os.environ.get(
        "OLDEX_TOKEN", "")
    return grpc.intercept_channel(channel, BearerToken(token)) if token else channel


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--server", default=os.environ.get("OLDEX_SERVER") or "127.0.0.1:50051",
                    help="HOST:PORT of oldex-server (default $OLDEX_SERVER, else 127.0.0.1:50051)")
    ap.add_argument("--timeout", type=float, default=10, help="seconds per call")
    ap.add_argument("--session", default="python-example", help="session to create")
    ap.add_argument("--tls-ca", help="PEM CA of the server's certificate: connect with TLS")
    ap.add_argument("--tls-cert", help="PEM client certificate (mutual TLS)")
    ap.add_argument("--tls-key", help="PEM private key of --tls-cert")
    ap.add_argument("--token-file", help="file holding a token (default $OLDEX_TOKEN)")
    args = ap.parse_args()
    try:
        return run(args)
    except grpc.RpcError as e:
        # What a user needs, not a traceback: where, and what the server (or gRPC) said.
        if e.code() in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED):
            print("oldex_example: error: cannot reach oldex-server at %s: %s" %
                  (args.server, e.details()), file=sys.stderr)
            return 3
        print("oldex_example: error: oldex-server at %s refused (%s): %s" %
              (args.server, e.code().name, e.details()), file=sys.stderr)
        return 1


def run(args):
    learner = learner_pb2_grpc.LearnerStub(open_channel(args))
    try:
        learner.CreateSession(learner_pb2.CreateSessionRequest(name=args.session),
                              timeout=args.timeout)
    except grpc.RpcError as e:
        # A robot token may not create sessions: it trains one an admin created for it.
        if e.code() not in (grpc.StatusCode.ALREADY_EXISTS, grpc.StatusCode.PERMISSION_DENIED):
            raise

    def requests():
        n = 0
        for name in ("waving", "cheer"):
            for k in range(5):
                n += 1
                yield learner_pb2.TrainRequest(session=args.session, request_id=n,
                                               sequences=[behaviour(name, "py", n, 0.1 * k)])
        yield learner_pb2.TrainRequest(session=args.session, request_id=n + 1, end_iteration=1)

    acked = 0
    for response in learner.StreamTrain(requests(), timeout=args.timeout):
        acked += 1
        for event in response.events:
            print("event: iteration %d, kind %s, context %d" %
                  (event.iteration, context_pb2.EventKind.Name(event.kind), event.to_context))
    print("acknowledged %d requests" % acked)

    query = behaviour("waving", "py", 0, 0.05)
    query.label = ""
    answer = learner.Classify(learner_pb2.ClassifyRequest(session=args.session, sequence=query),
                              timeout=args.timeout)
    scores = ", ".join("%s %.2f" % (s.label, s.probability) for s in answer.scores)
    print("classified: %s (context %d; %s; %d tests on the path)" %
          (answer.label, answer.context, scores, len(answer.path)))
    return 0 if answer.label == "waving" else 1


if __name__ == "__main__":
    sys.exit(main())
