// sqlite_scratch.h — a fixture with a fresh SQLite store (a real file in the test's scratch
// directory), for the server's unit tests.
#pragma once

#include <memory>

#include "server/store/sqlite_store.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::testing {

// SqliteScratch: store_ is open on dir_/oldex.db for the whole test.  A fixture that keeps
// objects referring to the store resets them in its TearDown before calling this one's.
class SqliteScratch : public ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    auto store = server::SqliteStore::Open((dir_ / "oldex.db").string());
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
  }
  void TearDown() override {
    store_.reset();
    ScratchDir::TearDown();
  }

  std::unique_ptr<server::Store> store_;
};

}  // namespace oldex::testing
