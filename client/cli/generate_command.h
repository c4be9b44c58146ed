// `mugl-client generate`: asks the server for `count` motions of one class
// and writes them with the exporters (JSON, NPY, BVH, HTML, glTF), exactly as
// mugl-sample writes the same request from the same checkpoint:
//
//   1. GetModelInfo (of the model version --model / --model-version select):
//      the classes (for client-side name resolution with
//      closest-name suggestions) and the skeleton (the export context).
//   2. Generate, streamed, with a progress bar on a terminal.
//   3. ExportMotions into --out; prints each file written, one per line.
//
// All or nothing: when the call fails part-way, no file is written. With
// --model or --model-version, one more line on stderr says which model and
// version generated the motions (Motion.model, Motion.version).
//
// Who may call it: mugl_client_main.cc and tests. Runs on the calling thread;
// no shared state.
#ifndef MUGL_CLIENT_CLI_GENERATE_COMMAND_H_
#define MUGL_CLIENT_CLI_GENERATE_COMMAND_H_

#include <cstdint>
#include <ostream>
#include <string>

#include "client/cli/client_options.h"
#include "client/cli/model_selector.h"
#include "client/cli/output_flags.h"

namespace mugl::client {

struct GenerateOptions {
  std::string class_text;  // id or name
  int count = 1;
  uint64_t seed = 0;     // 0: the server picks one (printed on stderr)
  OutputFlags output;    // --viewpoint ... --out (output_flags.h)
  bool progress = true;  // a progress bar when stderr is a terminal
  ModelSelector model;   // --model, --model-version
};

// Returns the process exit code (exit_code.h); paths written go to `out`,
// messages to `err`.
int RunGenerate(const ClientOptions& client, const GenerateOptions& options,
                std::ostream& out, std::ostream& err);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_GENERATE_COMMAND_H_
