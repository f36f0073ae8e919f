// chain_output.h — how oldexctl prints a chain's state (chain status, events --follow).
#pragma once

#include <string>

#include "oldex/v1/admin.pb.h"

namespace oldex::oldexctl {

// StateName: running, paused, done, … (the enum's name without CHAIN_STATE_, lower case).
std::string StateName(v1::ChainState s);

// ChainEnded: done, stopped or failed.
bool ChainEnded(v1::ChainState s);

// PrintChainProgress prints one line per chain update worth a line: state changes and
// finished repetitions (the per-behaviour updates are for -o json and GetChain).
void PrintChainProgress(const v1::Chain& c);

}  // namespace oldex::oldexctl
