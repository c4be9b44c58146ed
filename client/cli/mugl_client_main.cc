// mugl-client: the command-line client of mugl-server.
//
//   mugl-client generate --class hugging --count 4 --seed 7
//       --format bvh --out out/
//   mugl-client timeline --segment "walking towards:4s" --segment "shaking
//       hands" --segment hugging:3s --seed 7 --upsample --format glb --out out/
//   mugl-client actions | info | models | health
//   mugl-client generate --class hugging --model mugl --model-version canary
//   mugl-client load-checkpoint /models/new.mugl --token-file /run/secret
//
// docs/client.md describes every command, option and exit code.
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "client/cli/admin_commands.h"
#include "client/cli/client_options.h"
#include "client/cli/exit_code.h"
#include "client/cli/generate_command.h"
#include "client/cli/info_commands.h"
#include "client/cli/model_selector.h"
#include "client/cli/output_flags.h"
#include "client/cli/timeline_command.h"

namespace {

using mugl::client::ClientOptions;

// The output flags generate and timeline share (output_flags.h).
void AddOutputFlags(CLI::App* command, mugl::client::OutputFlags* flags) {
  command->add_option("--viewpoint", flags->viewpoint, "Camera 0, 1 or 2")
      ->capture_default_str();
  command
      ->add_option("--frame", flags->frame,
                   "camera (x right, y down, z away; metres) or y-up (y up, "
                   "origin at person 1's first root position)")
      ->capture_default_str()
      ->check(CLI::IsMember({"camera", "y-up"}));
  command->add_flag("--upsample", flags->upsample,
                    "4x temporal upsampling (rotations slerped, bones "
                    "exact)");
  command->add_flag("--no-rotations", flags->no_rotations,
                    "Leave the joint rotations out (not with --format "
                    "bvh, gltf or glb)");
  command
      ->add_option("--format,-f", flags->format,
                   "json, npy, bvh, html, gltf, glb or smplx (SMPL-X "
                   "parameters, one .npz per person)")
      ->capture_default_str()
      ->check(CLI::IsMember(
          {"json", "npy", "npz", "bvh", "html", "gltf", "glb", "smplx"},
          CLI::ignore_case));
  command
      ->add_option("--smplx-up", flags->smplx_up,
                   "With --format smplx: z (AMASS's z-up world) or y "
                   "(SMPL-X's own y-up)")
      ->capture_default_str()
      ->check(CLI::IsMember({"z", "y"}));
  command->add_option(
      "--body-model", flags->body_model,
      "Your SMPL-X model file (e.g. SMPLX_NEUTRAL.npz): with --format smplx "
      "its fitted betas, with gltf/glb its skinned mesh");
  command
      ->add_option("--num-betas", flags->num_betas,
                   "With --body-model: shape coefficients fitted")
      ->capture_default_str()
      ->check(CLI::Range(1, 300));
  command
      ->add_option("--out,-o", flags->out_dir,
                   "Output folder (created if missing)")
      ->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mugl-client: generates human motions (and timelines of action "
      "segments) on a mugl-server and writes them as JSON, NPY, BVH, HTML, "
      "glTF or SMPL-X files; lists the server's classes, "
      "models and versions; checks its health; swaps its checkpoint (admin)."};
  app.footer(mugl::client::ExitCodeTable());
  app.require_subcommand(1);
  app.fallthrough();  // global options may also follow the subcommand

  ClientOptions client;
  std::string token, token_file;
  bool tls = false;
  std::string ca_cert, tls_server_name;
  app.add_option("--target", client.main.target,
                 "host:port of the generation service (MotionGenerator, "
                 "health)")
      ->capture_default_str();
  app.add_option("--admin-target", client.admin.target,
                 "host:port of the admin service (load-checkpoint)")
      ->capture_default_str();
  app.add_flag("--tls", tls,
               "Speak TLS, trusting the system's root certificates (or "
               "--ca-cert)");
  app.add_option("--ca-cert", ca_cert,
                 "PEM file of the root certificates to trust (implies --tls)");
  app.add_option("--tls-server-name", tls_server_name,
                 "Name the server's certificate must carry, when it is not "
                 "the target's host");
  app.add_option("--token", token,
                 "Admin bearer token (visible to other users; prefer "
                 "--token-file)");
  app.add_option("--token-file", token_file,
                 "File holding the admin bearer token");
  app.add_option("--deadline", client.call.deadline_seconds,
                 "Seconds each call may take; 0 = no deadline")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  mugl::client::GenerateOptions generate;
  bool no_progress = false;
  CLI::App* generate_cmd = app.add_subcommand(
      "generate",
      "Generate motions and write one file per motion (one .npz archive for "
      "npy), named <class>_seed<seed>_<index>; prints each path written");
  generate_cmd
      ->add_option("--class,-c", generate.class_text,
                   "Action class: id (0-119) or name, case-insensitive")
      ->required();
  generate_cmd->add_option("--count,-n", generate.count, "Motions to generate")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  generate_cmd
      ->add_option("--seed", generate.seed,
                   "Seed: motion i is a function of (seed, i); 0 = the server "
                   "picks one (printed)")
      ->capture_default_str();
  AddOutputFlags(generate_cmd, &generate.output);
  generate_cmd->add_flag("--no-progress", no_progress,
                         "No progress bar (it is drawn only on a terminal)");

  mugl::client::TimelineOptions timeline;
  CLI::App* timeline_cmd = app.add_subcommand(
      "timeline",
      "Generate one long motion of action segments (docs/timelines.md) and "
      "write it as timeline_seed<seed>.<ext>, with its segments' frame "
      "ranges in timeline_seed<seed>.segments.json; prints each path "
      "written");
  timeline_cmd
      ->add_option("--segment,-s", timeline.segments,
                   "A segment, in playing order (repeat it): "
                   "<class>[:<duration>], the class an id or a name "
                   "(case-insensitive), the duration 4s, 4.5s or 2.5 "
                   "(seconds) or 30f (frames of the output); none: the "
                   "model's own length")
      ->required()
      ->allow_extra_args(false);  // one segment per --segment
  timeline_cmd
      ->add_option("--seed", timeline.seed,
                   "Seed: the timeline is a function of it; 0 = the server "
                   "picks one (printed)")
      ->capture_default_str();
  AddOutputFlags(timeline_cmd, &timeline.output);

  bool json = false;
  CLI::App* actions_cmd = app.add_subcommand(
      "actions", "List the action classes (id, people, name)");
  actions_cmd->add_flag("--json", json, "Print JSON");
  CLI::App* info_cmd = app.add_subcommand(
      "info", "Describe the model being served (version, checksum, sizes)");
  info_cmd->add_flag("--json", json, "Print JSON");
  mugl::client::ModelSelector selector;
  for (CLI::App* command :
       {generate_cmd, timeline_cmd, actions_cmd, info_cmd}) {
    command->add_option("--model", selector.model,
                        "Model to use, a name from `mugl-client models`; "
                        "default: the server's default model");
    command->add_option("--model-version", selector.version,
                        "Version of it: a number pins that version, a label "
                        "(e.g. canary) the version it names; default: the "
                        "model's default version");
  }
  CLI::App* models_cmd = app.add_subcommand(
      "models",
      "List the models and versions the server knows (state, labels, "
      "checkpoint; * marks the defaults)");
  models_cmd->add_flag("--json", json, "Print JSON");
  std::string checkpoint_path;
  CLI::App* load_cmd = app.add_subcommand(
      "load-checkpoint",
      "Admin: load a checkpoint from the server's disk and swap it in "
      "(--admin-target, --token or --token-file)");
  load_cmd
      ->add_option("path", checkpoint_path,
                   "Checkpoint path on the server's file system")
      ->required();
  load_cmd->add_flag("--json", json, "Print the new model's info as JSON");
  std::string load_model;
  load_cmd->add_option("--model", load_model,
                       "Model it becomes the next version of; default: the "
                       "server's default model");
  std::string health_service;
  CLI::App* health_cmd = app.add_subcommand(
      "health",
      "Check grpc.health.v1.Health: prints SERVING (exit 0) or NOT_SERVING "
      "(exit 4)");
  health_cmd->add_option("--service", health_service,
                         "Service to check; empty = the whole server");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? mugl::client::kExitOk : mugl::client::kExitUsage;
  }

  absl::StatusOr<std::string> resolved =
      mugl::client::ResolveToken(token, token_file);
  if (!resolved.ok()) {
    std::cerr << "mugl-client: " << resolved.status().message() << "\n";
    return mugl::client::kExitUsage;
  }
  client.call.token = *resolved;
  for (mugl::client::ChannelOptions* channel : {&client.main, &client.admin}) {
    channel->tls = tls;
    channel->ca_cert_path = ca_cert;
    channel->tls_server_name = tls_server_name;
  }
  generate.progress = !no_progress;
  generate.model = selector;
  timeline.model = selector;

  if (generate_cmd->parsed()) {
    return mugl::client::RunGenerate(client, generate, std::cout, std::cerr);
  }
  if (timeline_cmd->parsed()) {
    return mugl::client::RunTimeline(client, timeline, std::cout, std::cerr);
  }
  if (actions_cmd->parsed()) {
    return mugl::client::RunActions(client, selector, json, std::cout,
                                    std::cerr);
  }
  if (info_cmd->parsed()) {
    return mugl::client::RunInfo(client, selector, json, std::cout, std::cerr);
  }
  if (models_cmd->parsed()) {
    return mugl::client::RunModels(client, json, std::cout, std::cerr);
  }
  if (load_cmd->parsed()) {
    return mugl::client::RunLoadCheckpoint(client, checkpoint_path, load_model,
                                           json, std::cout, std::cerr);
  }
  if (health_cmd->parsed()) {
    return mugl::client::RunHealth(client, health_service, std::cout,
                                   std::cerr);
  }
  return mugl::client::kExitUsage;
}
