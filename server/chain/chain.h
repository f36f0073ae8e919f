// chain.h — the imitation game (paper Fig. 1, §3.1) run by the server between connected robots.
//
// Repetition r (1-based) has teacher robots[(r-1) % n] and student robots[r % n]; with one
// robot it imitates itself.  For each behaviour the teacher performs its motion plan (for the
// first teacher, the catalog's template), the student observes it and sends the sequence up,
// labelled with the behaviour; the session trains it (RobotLink), and the student's observed
// angles become its own plan for that behaviour.  After every behaviour of a repetition the
// session's iteration ends, so OLDEX decides once per repetition.
//
// Virtual bodies (docs/architecture.md#virtual-bodies): the teacher's CommandDone carries the poses
// its servos held; they go to the student as the stage its own virtual camera renders, so the
// student's angles come out of its own vision pipeline and error accumulates as in the paper.  A
// real student observes while the teacher performs (both commands are sent together).
//
// A robot that goes offline pauses the chain (state PAUSED, with the robot named); when it is
// back the command is sent again.  One offline for longer than offline_timeout_s (600 s) fails
// the chain, naming it; so does one that does not reconnect within it after a restart.  Progress
// goes to the session's events (WatchEvents) and to Get.
//
// Durable: the chain's record (spec, first iteration, state) is stored when it starts and when
// it ends (done, failed, or stopped by StopChain).  A server that stops (SIGTERM) or dies
// (kill -9) while a chain runs resumes it when it starts again (ResumeAll): its progress is
// rebuilt from the session's log — repetitions whose iteration ended are done (their summaries
// recomputed from their observations), each robot's plans are its latest observations, and in
// the repetition under way the behaviours whose observation is stored are not asked again.  The
// robots reconnect by themselves and re-send what was not acknowledged (stored once, by id).
//
// Thread safety: all methods may be called from any thread.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "oldex/v1/admin.pb.h"
#include "server/chain/robots.h"
#include "server/sessions/sessions.h"

namespace oldex::server {

class Chains {
 public:
  Chains(Sessions& sessions, Store& store, RobotRegistry& robots)
      : sessions_(sessions), store_(store), robots_(robots) {}
  ~Chains();  // StopAll

  // Start validates the request (INVALID_ARGUMENT: no robots, an unknown behaviour, a bad
  // repetition count, a damage entry naming a joint its robot does not have; NOT_FOUND: unknown
  // session; FAILED_PRECONDITION: the session's sequences are not 15 frames, the catalog's
  // length, or a robot is not connected to this session now) and starts the chain;
  // ALREADY_EXISTS while one runs on the session.  A robot that goes offline later pauses the
  // chain until it is back.  With `repair`, every robot is repaired first.
  absl::StatusOr<v1::Chain> Start(const v1::StartChainRequest& request);
  // Stop asks the chain to stop after the command in flight and waits for it; for a chain not
  // running here it answers as Get.  NOT_FOUND if the session never had a chain.
  absl::StatusOr<v1::Chain> Stop(const std::string& session);
  // Get: the session's chain, running or the latest one stored (also from before a restart);
  // NOT_FOUND if it never had one.
  absl::StatusOr<v1::Chain> Get(const std::string& session) const;
  // StopAll stops every chain after its command in flight, for a server that stops: their
  // records stay as they are, so the next start resumes them.
  void StopAll();
  // ResumeAll resumes the chains the store records as running or paused; returns how many.
  int ResumeAll();

 private:
  struct Run;
  struct Progress;
  // Launch starts `run` on its thread (caller holds mu_).
  void Launch(const std::shared_ptr<Run>& run, const std::shared_ptr<Session>& session,
              bool resume);
  absl::StatusOr<Progress> Rebuild(const Session& session, const v1::Chain& chain);
  // CheckRobots: every robot of `request` connected to its session, every damaged joint one its
  // robot has (Start's FAILED_PRECONDITION and INVALID_ARGUMENT).
  absl::Status CheckRobots(const v1::StartChainRequest& request) const;
  // Runner: one chain's thread, step by step (chain.cc).
  class Runner;

  Sessions& sessions_;
  Store& store_;
  RobotRegistry& robots_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Run>> runs_;
  std::atomic<bool> shutting_down_{false};
};

}  // namespace oldex::server
