// stop_signals.h — SIGINT and SIGTERM, which the serving programs (oldex-server, and
// oldex-robotd's `run` and `emulate-rcb1`) wait for with sigwait.
#pragma once

#include <pthread.h>
#include <signal.h>

namespace oldex::util {

// BlockStopSignals blocks SIGINT and SIGTERM in the calling thread (and so in every thread it
// starts afterwards) and returns them, for sigwait or sigtimedwait.  Call it before any thread
// starts.  Commands that do not serve leave the signals alone, so Ctrl-C and `timeout` stop
// them.
inline sigset_t BlockStopSignals();

// StopSignals is the set {SIGINT, SIGTERM}.
inline sigset_t StopSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  return signals;
}

inline sigset_t BlockStopSignals() {
  const sigset_t signals = StopSignals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

}  // namespace oldex::util
