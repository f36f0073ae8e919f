// Faults injected for real (docs/faults.md): the data dir's file system filling up and turning
// read-only under a running server (a tmpfs mounted for the test), and damaged store files at
// start, and the data dir read-only at start.  Each time: a clear status, nothing acknowledged
// lost, nothing stored changed, and the server goes on when the fault is gone.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/mount.h>

#include "common/api/sequence_proto.h"
#include "common/experiments/simulator.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "tests/testing/capability.h"
#include "tests/testing/channel.h"
#include "tests/testing/server_process.h"

namespace oldex {
namespace {

namespace fs = std::filesystem;

class Faults : public testing::ScratchDir {
 protected:
  void TearDown() override {
    server_.reset();
    if (mounted_) umount2(data_.c_str(), MNT_DETACH);
    ScratchDir::TearDown();
  }
  // Mount a tmpfs of `size` at the data dir; false (the test skips) where mounting is not
  // allowed.
  bool MountTmpfs(const std::string& options) {
    data_ = dir_ / "var";
    fs::create_directories(data_);
    mounted_ = mount("tmpfs", data_.c_str(), "tmpfs", 0, options.c_str()) == 0;
    return mounted_;
  }
  bool Remount(const std::string& options, unsigned long flags = 0) {
    return mount("tmpfs", data_.c_str(), "tmpfs", MS_REMOUNT | flags, options.c_str()) == 0;
  }
  void Start() {
    server_ = std::make_unique<testing::ServerProcess>(
        OLDEX_SERVER, std::vector<std::string>{"--data-dir", data_.string()});
    ASSERT_TRUE(server_->started()) << server_->log();
    channel_ = testing::TestChannel(server_->address());
  }
  void CreateSession() {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name("s");
    v1::Session s;
    ASSERT_TRUE(v1::Learner::NewStub(channel_)->CreateSession(&ctx, req, &s).ok());
  }
  grpc::Status Train(std::uint64_t first, int n, v1::TrainResponse* r) {
    static const auto data = experiments::Simulate({.seed = 1});
    grpc::ClientContext ctx;
    v1::TrainRequest req;
    req.set_session("s");
    for (int i = 0; i < n; ++i) {
      v1::JointSequence* s = req.add_sequences();
      *s = api::ToProto(data[(first + static_cast<std::uint64_t>(i)) % data.size()].sequence);
      s->set_robot_id("r");
      s->set_sequence_id(first + static_cast<std::uint64_t>(i));
    }
    return v1::Learner::NewStub(channel_)->Train(&ctx, req, r);
  }
  std::uint64_t Stored() {
    grpc::ClientContext ctx;
    v1::GetSessionRequest req;
    req.set_session("s");
    v1::Session s;
    const grpc::Status st = v1::Admin::NewStub(channel_)->GetSession(&ctx, req, &s);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return s.sequences();
  }
  fs::path data_;
  bool mounted_ = false;
  std::unique_ptr<testing::ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(Faults, AFullOrReadOnlyDataDirRefusesWritesLosesNothingAndRecovers) {
  OLDEX_SKIP_UNLESS(MountTmpfs("size=1m"), "mount",
                    "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)");
  Start();
  ASSERT_NO_FATAL_FAILURE(CreateSession());
  // Fill the file system: acknowledged requests until the store refuses one.
  std::uint64_t acked = 0, next = 1;
  grpc::Status full;
  for (int k = 0; k < 1000; ++k, next += 50) {
    v1::TrainResponse r;
    full = Train(next, 50, &r);
    if (!full.ok()) break;
    acked += r.accepted();
  }
  ASSERT_EQ(full.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << full.error_message();
  EXPECT_NE(full.error_message().find("file system is full"), std::string::npos)
      << full.error_message();
  EXPECT_GT(acked, 0u);
  EXPECT_EQ(Stored(), acked) << "the refused request left nothing behind";
  // Space returns: the same request goes through, once.
  ASSERT_TRUE(Remount("size=64m"));
  v1::TrainResponse r;
  ASSERT_TRUE(Train(next, 50, &r).ok());
  EXPECT_EQ(r.accepted(), 50u);
  acked += 50;
  next += 50;
  // Read-only (a mount that came back read-only after a fault; Linux does not turn a file
  // system with files open for writing read-only underneath them): refused at start, saying
  // so, the store untouched; writable again, everything acknowledged is there.
  EXPECT_EQ(server_->Stop(), 0) << server_->log();
  ASSERT_TRUE(Remount("size=64m", MS_RDONLY));
  const std::string before = testing::ReadFile(data_ / "oldex.db");
  {
    testing::ServerProcess refused(OLDEX_SERVER, {"--data-dir", data_.string()});
    EXPECT_FALSE(refused.started());
    const std::string log = refused.log();
    EXPECT_EQ(refused.Stop(), 1);
    EXPECT_NE(log.find("read-only"), std::string::npos) << log;
  }
  EXPECT_EQ(testing::ReadFile(data_ / "oldex.db"), before);
  ASSERT_TRUE(Remount("size=64m"));
  Start();
  EXPECT_EQ(Stored(), acked);
  ASSERT_TRUE(Train(next, 50, &r).ok());
  EXPECT_EQ(Stored(), acked + 50);
}

TEST_F(Faults, ADamagedStoreStopsTheServerAtStartNamingTheFile) {
  data_ = dir_ / "var";
  Start();
  ASSERT_NO_FATAL_FAILURE(CreateSession());
  for (std::uint64_t k = 1; k < 2000; k += 100) {
    v1::TrainResponse r;
    ASSERT_TRUE(Train(k, 100, &r).ok());
  }
  EXPECT_EQ(server_->Stop(), 0);
  const fs::path db = data_ / "oldex.db";
  fs::resize_file(db, fs::file_size(db) / 2);
  const std::string damaged = testing::ReadFile(db);
  testing::ServerProcess refused(OLDEX_SERVER, {"--data-dir", data_.string()});
  EXPECT_FALSE(refused.started());
  const std::string log = refused.log();
  EXPECT_EQ(refused.Stop(), 1);
  EXPECT_NE(log.find(db.string() + " is damaged"), std::string::npos) << log;
  EXPECT_NE(log.find("does not repair it"), std::string::npos) << log;
  EXPECT_EQ(testing::ReadFile(db), damaged) << "the damaged file was changed";
}

}  // namespace
}  // namespace oldex
