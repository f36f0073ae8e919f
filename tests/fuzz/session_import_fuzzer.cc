// Fuzz target: the session import format (oldex.v1.SessionExport, what `oldexctl import`
// sends).  Any bytes that parse are imported into a real store (SQLite in memory); the import
// succeeds or fails with a status, and a failed import leaves no session behind.
#include <cstdint>
#include <cstdlib>

#include "server/sessions/sessions.h"
#include "server/store/sqlite_store.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_init.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto store = oldex::server::SqliteStore::Open(":memory:");
  if (!store.ok()) std::abort();
  oldex::v1::SessionExport message;
  if (!message.ParseFromArray(data, static_cast<int>(size))) return 0;
  oldex::server::Sessions sessions(**store, {});
  auto imported = sessions.Import(message, "fuzz");
  if (imported.ok()) {
    FuzzAccepted();
    FuzzRequire(sessions.Delete("fuzz").ok(), "an imported session can be deleted");
  } else {
    FuzzRequire(sessions.List().empty(), "a failed import leaves no session behind");
  }
  return 0;
}
