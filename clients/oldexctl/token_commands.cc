// token_commands.cc — oldexctl token create|list|revoke.
#include "clients/oldexctl/server_call.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <memory>

#include "absl/strings/ascii.h"
#include "absl/strings/str_join.h"
#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "common/net/call.h"
#include "common/net/channel.h"
#include "common/net/tls.h"
#include "common/util/exit_codes.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

using client::ProtoJson;

namespace {

std::string RoleName(v1::TokenRole r) { return EnumName(v1::TokenRole_Name(r), "TOKEN_ROLE_"); }

std::string When(std::int64_t unix_ms) {
  if (unix_ms == 0) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%SZ", &tm);
  return text;
}

void PrintToken(const v1::TokenInfo& t) {
  std::printf("%-17s %-7s %-10s %-20s %-21s %-21s %s\n", t.id().c_str(), RoleName(t.role()).c_str(),
              t.robot().empty() ? "-" : t.robot().c_str(),
              t.sessions().empty() ? "-" : absl::StrJoin(t.sessions(), ",").c_str(),
              When(t.created_unix_ms()).c_str(), When(t.revoked_unix_ms()).c_str(),
              t.description().c_str());
}

void AddTokenCreateCommand(CLI::App& token) {
  Command k =
      NewCommand(token, "create",
                 "Create a token and print it (once: the server cannot show it again).", false);
  auto c = k.c;
  auto role = std::make_shared<std::string>();
  auto robot = std::make_shared<std::string>();
  auto sessions = std::make_shared<std::vector<std::string>>();
  auto description = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  k.app->add_option("--role", *role, "admin, robot or reader")
      ->required()
      ->check(CLI::IsMember({"admin", "robot", "reader"}));
  k.app->add_option("--robot", *robot, "robot tokens: the robot id it authenticates");
  k.app->add_option("--sessions", *sessions, "robot tokens: the sessions it may write to")
      ->delimiter(',');
  k.app->add_option("--description", *description, "who or what holds it");
  k.app->add_option("--out", *out, "write the token to this file (mode 0600) instead of stdout");
  k.app->footer(std::string(util::kExitCodesHelp) +
                "\nExample:\n  oldexctl token create --role robot --robot r1 --sessions demo "
                "--out r1.token");
  OnRun(k.app, c, [c, role, robot, sessions, description, out](Stubs& s) {
    v1::CreateTokenRequest req;
    v1::TokenRole r = v1::TOKEN_ROLE_UNSPECIFIED;
    v1::TokenRole_Parse("TOKEN_ROLE_" + absl::AsciiStrToUpper(*role), &r);
    req.set_role(r);
    req.set_robot(*robot);
    for (const auto& x : *sessions) req.add_sessions(x);
    req.set_description(*description);
    const auto made = Call(*c, *s.admin, &v1::Admin::Stub::CreateToken, req);
    if (!out->empty()) {
      if (auto w = net::WriteSecretFile(*out, made.token() + "\n"); !w.ok()) {
        throw CommandError{
            absl::StrCat(w.message(), "; the token ", made.info().id(), " was created: revoke it")};
      }
      std::fprintf(stderr, "token %s (%s) written to %s\n", made.info().id().c_str(), role->c_str(),
                   out->c_str());
      if (c->output == "json") std::printf("%s", ProtoJson(made.info()).c_str());
      return;
    }
    if (PrintedJson(*c, made)) return;
    std::printf("%s\n", made.token().c_str());
    std::fprintf(stderr,
                 "token %s (%s): shown once; send it as \"authorization: Bearer "
                 "TOKEN\" (oldexctl/robotd: --token-file or OLDEX_TOKEN)\n",
                 made.info().id().c_str(), role->c_str());
  });
}

void AddTokenListCommand(CLI::App& token) {
  Command k = NewCommand(token, "list", "List the tokens (ids, roles, robots, sessions).", false);
  auto c = k.c;
  OnRun(k.app, c, [c](Stubs& s) {
    const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListTokens, v1::ListTokensRequest());
    if (PrintedJson(*c, r)) return;
    std::printf("%-17s %-7s %-10s %-20s %-21s %-21s %s\n", "ID", "ROLE", "ROBOT", "SESSIONS",
                "CREATED", "REVOKED", "DESCRIPTION");
    for (const auto& t : r.tokens()) PrintToken(t);
  });
}

void AddTokenRevokeCommand(CLI::App& token) {
  Command k =
      NewCommand(token, "revoke", "Revoke a token: calls with it are refused at once.", false);
  auto c = k.c;
  auto id = std::make_shared<std::string>();
  k.app->add_option("ID", *id, "the token's id (oldexctl token list)")->required();
  OnRun(k.app, c, [c, id](Stubs& s) {
    v1::RevokeTokenRequest req;
    req.set_id(*id);
    const auto r = Call(*c, *s.admin, &v1::Admin::Stub::RevokeToken, req);
    if (PrintedJson(*c, r)) return;
    std::printf("revoked %s (%s) at %s\n", r.id().c_str(), RoleName(r.role()).c_str(),
                When(r.revoked_unix_ms()).c_str());
  });
}

}  // namespace

// AddTokenCommands adds `token create|list|revoke` (docs/security.md).
void AddTokenCommands(CLI::App& app) {
  CLI::App* token = app.add_subcommand(
      "token",
      "Access tokens (admin token needed): create one for an admin, a robot or a dashboard "
      "(reader), list them, revoke one.  The server keeps only a hash of each secret.");
  token->require_subcommand(1);
  token->footer(util::kExitCodesHelp);
  AddTokenCreateCommand(*token);
  AddTokenListCommand(*token);
  AddTokenRevokeCommand(*token);
}

}  // namespace oldex::oldexctl
