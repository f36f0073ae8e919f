#include "clients/oldexctl/chain_output.h"

#include <cstdio>

#include "absl/strings/match.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "clients/oldexctl/server_call.h"

namespace oldex::oldexctl {

std::string StateName(v1::ChainState s) { return EnumName(v1::ChainState_Name(s), "CHAIN_STATE_"); }

bool ChainEnded(v1::ChainState s) {
  return s == v1::CHAIN_STATE_DONE || s == v1::CHAIN_STATE_STOPPED || s == v1::CHAIN_STATE_FAILED;
}

void PrintChainProgress(const v1::Chain& c) {
  if (c.state() == v1::CHAIN_STATE_RUNNING && !absl::EndsWith(c.message(), " done")) return;
  std::string extra;
  if (!c.done().empty() && absl::EndsWith(c.message(), " done")) {
    const v1::RepetitionSummary& d = c.done(c.done_size() - 1);
    extra = absl::StrFormat("  (%s -> %s, joints %s, error vs catalog mean %.2f max %.2f deg)",
                            d.teacher(), d.student(), absl::StrJoin(d.joint_names(), ","),
                            d.mean_abs_error_deg(), d.max_abs_error_deg());
  }
  std::printf("chain %-8s %s%s\n", StateName(c.state()).c_str(), c.message().c_str(),
              extra.c_str());
}

}  // namespace oldex::oldexctl
