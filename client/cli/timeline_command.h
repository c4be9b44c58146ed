// `mugl-client timeline`: asks the server for one timeline (issue 24,
// docs/timelines.md) made of the --segment list, "<class>[:<duration>]"
// each (motion/timeline/segment_text.h), and writes its one motion with the
// exporters, as mugl-sample writes the same timeline from the same
// checkpoint, byte for byte:
//
//   1. GetModelInfo (of the model version --model / --model-version select):
//      the classes, for client-side name resolution with closest-name
//      suggestions, and the skeleton (the export context).
//   2. GenerateTimeline, every TimelinePart read and checked
//      (timeline_assembly.h).
//   3. ExportMotions with the file stem "timeline_seed<seed>" into --out,
//      then "timeline_seed<seed>.segments.json" (motion/export/
//      timeline_files.h); prints each file written, one per line.
//
// All or nothing: a malformed --segment (exit 2), a refused request (exit
// 3, naming the --segment the server's message is about), or a broken
// stream (exit 1) writes no file. Says the seed the server picked on stderr
// when --seed is 0, and with --model or --model-version which model and
// version made the timeline. No progress bar: the parts arrive at once,
// after the composition.
//
// Who may call it: mugl_client_main.cc and tests. Runs on the calling thread;
// no shared state.
#ifndef MUGL_CLIENT_CLI_TIMELINE_COMMAND_H_
#define MUGL_CLIENT_CLI_TIMELINE_COMMAND_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "client/cli/client_options.h"
#include "client/cli/model_selector.h"
#include "client/cli/output_flags.h"

namespace mugl::client {

struct TimelineOptions {
  std::vector<std::string> segments;  // --segment, in playing order
  uint64_t seed = 0;  // 0: the server picks one (printed on stderr)
  OutputFlags output;
  ModelSelector model;  // --model, --model-version
};

// Returns the process exit code (exit_code.h); paths written go to `out`,
// messages to `err`.
int RunTimeline(const ClientOptions& client, const TimelineOptions& options,
                std::ostream& out, std::ostream& err);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_TIMELINE_COMMAND_H_
