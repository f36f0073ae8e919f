// Any gRPC client: the Python example (clients/python, grpcio from Debian, stubs generated
// from the repository's protos) against the real server.
#include <gtest/gtest.h>

#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"

namespace {

using PythonClient = oldex::testing::ScratchDir;

TEST_F(PythonClient, CreatesASessionStreamsAnIterationAndClassifies) {
  oldex::testing::ServerProcess server(OLDEX_SERVER, {"--data-dir", (dir_ / "data").string()});
  ASSERT_TRUE(server.started()) << server.log();
  const auto r = oldex::testing::RunCommand("PYTHONPATH=" PY_STUBS " /usr/bin/python3 " PY_EXAMPLE
                                            " --server " +
                                            server.address() + " --session py 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("event: iteration 1, kind EVENT_KIND_START, context 0"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("acknowledged 11 requests"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("classified: waving (context 0;"), std::string::npos) << r.out;
  // Run again: the session exists, the sequences are duplicates, the iteration end a retry.
  const auto again = oldex::testing::RunCommand("PYTHONPATH=" PY_STUBS
                                                " /usr/bin/python3 " PY_EXAMPLE " --server " +
                                                server.address() + " --session py 2>&1");
  EXPECT_EQ(again.exit_code, 0) << again.out;
  EXPECT_EQ(again.out.find("event:"), std::string::npos) << again.out;
}

// The example finds the server as oldexctl does ($OLDEX_SERVER), and a server that is not there
// is one line saying where it looked, exit 3, no traceback.
TEST_F(PythonClient, FindsTheServerInTheEnvironmentAndSaysWhenItIsNotThere) {
  oldex::testing::ServerProcess server(OLDEX_SERVER, {"--data-dir", (dir_ / "data").string()});
  ASSERT_TRUE(server.started()) << server.log();
  const auto r = oldex::testing::RunCommand("OLDEX_SERVER=" + server.address() +
                                            " PYTHONPATH=" PY_STUBS " /usr/bin/python3 " PY_EXAMPLE
                                            " --session env 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("classified: waving"), std::string::npos) << r.out;
  const auto down = oldex::testing::RunCommand("OLDEX_SERVER=127.0.0.1:1 PYTHONPATH=" PY_STUBS
                                               " /usr/bin/python3 " PY_EXAMPLE " --timeout 5 2>&1");
  EXPECT_EQ(down.exit_code, 3) << down.out;
  EXPECT_EQ(down.out.rfind("oldex_example: error: cannot reach oldex-server at 127.0.0.1:1: ", 0),
            0u)
      << down.out;
  EXPECT_EQ(down.out.find("Traceback"), std::string::npos) << down.out;
}

}  // namespace
