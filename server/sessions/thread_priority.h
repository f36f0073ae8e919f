// thread_priority.h — training yields the CPU to classification.
//
// Classify must answer in about a millisecond while the same cores train (issue: Classify p99
// under ingest load).  Training runs on the threads of the ingest handlers (Train: gRPC's
// synchronous pool; StreamTrain and RobotLink.Connect: the TrainingPool, training_pool.h), and
// those threads lower their own priority to the configured nice value the first time they do
// so; Classify, and the streams' reads and writes, run on gRPC's callback threads, which never
// train.  Linux's scheduler then runs a woken Classify ahead of the training threads,
// while training still gets every idle cycle.
//
// An unprivileged process cannot raise a thread's priority back, so a pool thread that once
// trained stays lowered: the other synchronous calls it serves (Admin) run at training's
// priority, which is what they are next to Classify.
//
// Thread safety: SetIngestNice before serving; LowerForIngest from any thread.
#pragma once

namespace oldex::server {

// SetIngestNice sets the nice value ingest threads take (0 = leave them as they are).
void SetIngestNice(int nice);

// LowerForIngest gives the calling thread the ingest nice value (once per thread; a failure is
// logged once and changes nothing else).
void LowerForIngest();

}  // namespace oldex::server
