#!/usr/bin/python3
"""A small oldex client in Python, on oldex.Client (docs/python.md).

Creates a session, streams one iteration of sequences for two behaviours (StreamTrain),
then classifies a new sequence and prints the answer.  From the build tree:

    PYTHONPATH=build/clients/python/pkg /usr/bin/python3 clients/python/examples/oldex_example.py \
        --server 127.0.0.1:50051 --session demo

The server is --server, else $OLDEX_SERVER, else 127.0.0.1:50051 (as for oldexctl).  Exit codes
as oldexctl's: 0 done, 1 refused (or a wrong answer), 3 the server cannot be reached.

With TLS (docs/security.md) add --tls-ca ca.pem (and --tls-cert/--tls-key for mutual TLS);
with a server that requires tokens, --token-file FILE or OLDEX_TOKEN.
"""

import argparse
import math
import sys

import grpc

from oldex import Client, ServerError, sequence
from oldex.v1 import context_pb2


def behaviour(name, sequence_id, phase, label=None):
    """A 15-frame two-joint sequence: 'waving' swings twice, 'cheer' once, higher.  Labelled
    with the behaviour's name unless `label` says otherwise ("" to classify it)."""
    cycles, base = (2, 40.0) if name == "waving" else (1, 120.0)
    swing = [30.0 * math.sin(2 * math.pi * cycles * f / 15 + phase) for f in range(15)]
    return sequence(name if label is None else label, "py", sequence_id, {"theta2": [base + s for s in swing],
                                              "theta3": [90.0 + s / 2 for s in swing]},
                    iteration=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--server", help="HOST:PORT of oldex-server (default $OLDEX_SERVER, else "
                    "127.0.0.1:50051)")
    ap.add_argument("--timeout", type=float, default=10, help="seconds per call")
    ap.add_argument("--session", default="python-example", help="session to create")
    ap.add_argument("--tls-ca", help="PEM CA of the server's certificate: connect with TLS")
    ap.add_argument("--tls-cert", help="PEM client certificate (mutual TLS)")
    ap.add_argument("--tls-key", help="PEM private key of --tls-cert")
    ap.add_argument("--token-file", help="file holding a token (default $OLDEX_TOKEN)")
    args = ap.parse_args()
    client = Client(args.server, tls_ca=args.tls_ca, tls_cert=args.tls_cert,
                    tls_key=args.tls_key, token_file=args.token_file, timeout=args.timeout)
    try:
        return run(client, args.session)
    except ServerError as e:
        print(f"oldex_example: error: {e}", file=sys.stderr)  # where, and what was said
        return 3 if e.unreachable else 1


def run(client, session):
    try:
        client.create_session(session)
    except ServerError as e:
        # A robot token may not create sessions: it trains one an admin created for it.
        if e.code not in (grpc.StatusCode.ALREADY_EXISTS, grpc.StatusCode.PERMISSION_DENIED):
            raise
    batches = [([behaviour(name, 5 * i + k + 1, 0.1 * k)], 0)
               for i, name in enumerate(("waving", "cheer")) for k in range(5)]
    acked = 0
    for response in client.stream_train(session, batches + [([], 1)]):
        acked += 1
        for event in response.events:
            print("event: iteration %d, kind %s, context %d" %
                  (event.iteration, context_pb2.EventKind.Name(event.kind), event.to_context))
    print("acknowledged %d requests" % acked)

    answer = client.classify(session, behaviour("waving", 0, 0.05, label=""))
    scores = ", ".join("%s %.2f" % (s.label, s.probability) for s in answer.scores)
    print("classified: %s (context %d; %s; %d tests on the path)" %
          (answer.label, answer.context, scores, len(answer.path)))
    return 0 if answer.label == "waving" else 1


if __name__ == "__main__":
    sys.exit(main())
