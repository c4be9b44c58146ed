// A class the user named on the command line (--class, --segment), resolved
// on the client against the server's ModelInfo actions (id or name,
// case-insensitive), with the closest names when it names none: the request
// then carries the class as given (an id or a name), so the server has the
// last word, and a command that the server refuses says both. Shared by the
// generate and timeline commands.
//
// Who may call it: the client's commands. Pure; thread-safe.
#ifndef MUGL_CLIENT_CLI_CLASS_RESOLUTION_H_
#define MUGL_CLIENT_CLI_CLASS_RESOLUTION_H_

#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "motion/class_lookup.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::client {

// The classes of `info`, by id.
ClassLookup ClassesOf(const v1::ModelInfo& info);

// How the class text `text` goes into a request: an id (known, or digits
// the server is to judge) or a name; and, when it names none of `classes`,
// why in plain words, starting with `field` (e.g. "--class: no class is
// called \"hugg\"; did you mean \"hugging\"? (mugl-client actions lists
// them all)").
struct ResolvedClass {
  std::optional<int> class_id;  // else class_name
  std::string class_name;
  std::optional<std::string> unknown;
};
ResolvedClass ResolveClassText(const ClassLookup& classes,
                               absl::string_view text, absl::string_view field);

// Sets the request's class_id or class_name (GenerateRequest,
// TimelineSegment).
template <typename Message>
void SetRequestClass(const ResolvedClass& resolved, Message* message) {
  if (resolved.class_id.has_value()) {
    message->set_class_id(*resolved.class_id);
  } else {
    message->set_class_name(resolved.class_name);
  }
}

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_CLASS_RESOLUTION_H_
