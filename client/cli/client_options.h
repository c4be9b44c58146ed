// The options every mugl-client command shares: where the generation and the
// admin services are, TLS, the admin token and the per-call deadline.
//
// Plain value type filled by the command line (mugl_client_main.cc); read by
// the commands. Not synchronised.
#ifndef MUGL_CLIENT_CLI_CLIENT_OPTIONS_H_
#define MUGL_CLIENT_CLI_CLIENT_OPTIONS_H_

#include <string>

#include "client/cli/call_options.h"
#include "client/cli/channel.h"

namespace mugl::client {

inline ChannelOptions TargetOnly(const std::string& target) {
  ChannelOptions options;
  options.target = target;
  return options;
}

struct ClientOptions {
  // MotionGenerator and health (--target).
  ChannelOptions main = TargetOnly("localhost:50051");
  // ModelAdmin (--admin-target); TLS settings are copied from `main`.
  ChannelOptions admin = TargetOnly("localhost:50052");
  // Deadline for every call; token (resolved from --token/--token-file) is
  // sent on admin calls only.
  CallOptions call;
};

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_CLIENT_OPTIONS_H_
