#!/usr/bin/python3
"""A small oldex client in Python: any gRPC client can use the server.

Creates a session, streams one iteration of sequences for two behaviours (StreamTrain),
then classifies a new sequence and prints the answer.  Stubs come from the repository's
protos, generated at build time (never committed):

    PYTHONPATH=build/clients/python/gen /usr/bin/python3 clients/python/oldex_example.py \
        --server 127.0.0.1:50051 --session demo
"""

import argparse
import math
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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--server", required=True, help="HOST:PORT of oldex-server")
    ap.add_argument("--session", default="python-example", help="session to create")
    args = ap.parse_args()

    channel = grpc.insecure_channel(args.server)
    learner = learner_pb2_grpc.LearnerStub(channel)
    try:
        learner.CreateSession(learner_pb2.CreateSessionRequest(name=args.session))
    except grpc.RpcError as e:
        if e.code() != grpc.StatusCode.ALREADY_EXISTS:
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
    for response in learner.StreamTrain(requests()):
        acked += 1
        for event in response.events:
            print("event: iteration %d, kind %s, context %d" %
                  (event.iteration, context_pb2.EventKind.Name(event.kind), event.to_context))
    print("acknowledged %d requests" % acked)

    query = behaviour("waving", "py", 0, 0.05)
    query.label = ""
    answer = learner.Classify(learner_pb2.ClassifyRequest(session=args.session, sequence=query))
    scores = ", ".join("%s %.2f" % (s.label, s.probability) for s in answer.scores)
    print("classified: %s (context %d; %s; %d tests on the path)" %
          (answer.label, answer.context, scores, len(answer.path)))
    return 0 if answer.label == "waving" else 1


if __name__ == "__main__":
    sys.exit(main())
