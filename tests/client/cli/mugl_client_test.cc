// End-to-end tests of mugl-client: the built binary against an in-process
// mugl-server on 127.0.0.1 (port 0) serving a small random checkpoint, with
// files compared byte for byte with what mugl-sample writes for the same
// request, and every documented exit code.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "motion/file_io.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "server/server.h"
#include "tests/client/cli/client_test_support.h"
#include "tests/motion/body/synthetic_body_model.h"

namespace mugl::testing {
namespace {

using ::mugl::server::MuglServer;
using ::mugl::server::ServerOptions;

constexpr char kToken[] = "s3cret-admin-token";

ServerOptions LoopbackOptions(const std::string& checkpoint) {
  ServerOptions options;
  options.address = "127.0.0.1:0";
  options.admin_address = "127.0.0.1:0";
  options.metrics_address = "";  // not needed here
  options.checkpoint_path = checkpoint;
  return options;
}

class MuglClientTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(NewTempDir("mugl-client-test-"));
    checkpoint_ = new std::string(*dir_ + "/random-v1.mugl");
    ASSERT_TRUE(WriteRandomCheckpoint(*checkpoint_, "v1", 1).ok());
    ServerOptions options = LoopbackOptions(*checkpoint_);
    options.admin_token = kToken;
    auto server = MuglServer::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = server->release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  static std::string Target() {
    return absl::StrCat("127.0.0.1:", server_->port());
  }
  static std::string AdminTarget() {
    return absl::StrCat("127.0.0.1:", server_->admin_port());
  }

  // mugl-client with `args` after the target.
  static CommandResult Client(std::vector<std::string> args,
                              const std::string& target = Target()) {
    std::vector<std::string> argv = {BuiltTool("client/cli/mugl-client"),
                                     "--target", target};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv);
  }

  // Runs the same generate request through mugl-client and mugl-sample and
  // checks that both wrote the same files, byte for byte.
  static void ExpectSameFilesAsSample(const std::vector<std::string>& request,
                                      const std::string& format,
                                      int expected_files) {
    static int run = 0;
    const std::string client_dir = absl::StrCat(*dir_, "/client", run);
    const std::string sample_dir = absl::StrCat(*dir_, "/sample", run);
    ++run;
    std::vector<std::string> client_args = {"generate", "--format", format,
                                            "--out", client_dir};
    client_args.insert(client_args.end(), request.begin(), request.end());
    CommandResult client = Client(client_args);
    ASSERT_EQ(client.exit_code, 0) << client.err;

    std::vector<std::string> sample_argv = {BuiltTool("tools/mugl-sample"),
                                            "--checkpoint",
                                            *checkpoint_,
                                            "--format",
                                            format,
                                            "--out",
                                            sample_dir};
    sample_argv.insert(sample_argv.end(), request.begin(), request.end());
    CommandResult sample = RunCommand(sample_argv);
    ASSERT_EQ(sample.exit_code, 0) << sample.err;

    const std::vector<std::string> client_files = ListFiles(client_dir);
    const std::vector<std::string> sample_files = ListFiles(sample_dir);
    ASSERT_EQ(static_cast<int>(client_files.size()), expected_files)
        << client.out;
    ASSERT_EQ(client_files, sample_files);
    for (const std::string& name : client_files) {
      absl::StatusOr<std::string> a = ReadWholeFile(client_dir + "/" + name);
      absl::StatusOr<std::string> b = ReadWholeFile(sample_dir + "/" + name);
      ASSERT_TRUE(a.ok() && b.ok());
      EXPECT_TRUE(*a == *b) << name << " differs (" << a->size() << " vs "
                            << b->size() << " bytes)";
      // It prints what it wrote.
      EXPECT_NE(client.out.find(client_dir + "/" + name), std::string::npos);
    }
  }

  // Runs the same timeline request (the --segment flags and the rest)
  // through `mugl-client timeline` and `mugl-sample --segment` and checks
  // that both wrote the same files, byte for byte: `expected` names them.
  static void ExpectSameTimelineAsSample(
      const std::vector<std::string>& request, const std::string& format,
      const std::vector<std::string>& expected) {
    static int run = 0;
    const std::string client_dir = absl::StrCat(*dir_, "/tl-client", run);
    const std::string sample_dir = absl::StrCat(*dir_, "/tl-sample", run);
    ++run;
    std::vector<std::string> client_args = {"timeline", "--format", format,
                                            "--out", client_dir};
    client_args.insert(client_args.end(), request.begin(), request.end());
    CommandResult client = Client(client_args);
    ASSERT_EQ(client.exit_code, 0) << client.err;
    EXPECT_EQ(client.err, "");

    std::vector<std::string> sample_argv = {BuiltTool("tools/mugl-sample"),
                                            "--checkpoint",
                                            *checkpoint_,
                                            "--format",
                                            format,
                                            "--out",
                                            sample_dir};
    sample_argv.insert(sample_argv.end(), request.begin(), request.end());
    CommandResult sample = RunCommand(sample_argv);
    ASSERT_EQ(sample.exit_code, 0) << sample.err;

    const std::vector<std::string> client_files = ListFiles(client_dir);
    ASSERT_EQ(client_files, expected) << client.out;
    ASSERT_EQ(ListFiles(sample_dir), expected) << sample.out;
    std::string printed;
    for (const std::string& name : client_files) {
      absl::StatusOr<std::string> a = ReadWholeFile(client_dir + "/" + name);
      absl::StatusOr<std::string> b = ReadWholeFile(sample_dir + "/" + name);
      ASSERT_TRUE(a.ok() && b.ok());
      EXPECT_TRUE(*a == *b) << name << " differs (" << a->size() << " vs "
                            << b->size() << " bytes)";
      // It prints what it wrote.
      EXPECT_NE(client.out.find(client_dir + "/" + name + "\n"),
                std::string::npos)
          << client.out;
    }
    EXPECT_EQ(std::count(client.out.begin(), client.out.end(), '\n'),
              static_cast<int>(expected.size()))
        << client.out;
  }

  static std::string* dir_;
  static std::string* checkpoint_;
  static MuglServer* server_;
};

std::string* MuglClientTest::dir_ = nullptr;
std::string* MuglClientTest::checkpoint_ = nullptr;
MuglServer* MuglClientTest::server_ = nullptr;

TEST_F(MuglClientTest, JsonMatchesSample) {
  ExpectSameFilesAsSample(
      {"--class", "class_003", "--count", "3", "--seed", "7"}, "json", 3);
}

TEST_F(MuglClientTest, JsonYUpViewpointUpsampledMatchesSample) {
  ExpectSameFilesAsSample({"--class", "19", "--count", "2", "--seed", "11",
                           "--viewpoint", "1", "--frame", "y-up", "--upsample"},
                          "json", 2);
}

TEST_F(MuglClientTest, NpyMatchesSample) {
  ExpectSameFilesAsSample(
      {"--class", "CLASS_042", "--count", "4", "--seed", "7"}, "npy", 1);
}

TEST_F(MuglClientTest, BvhMatchesSampleWithOneFilePerPerson) {
  // Class 19 has two people: two files per motion.
  ExpectSameFilesAsSample({"--class", "class_019", "--count", "2", "--seed",
                           "5", "--frame", "y-up"},
                          "bvh", 4);
  ExpectSameFilesAsSample(
      {"--class", "class_001", "--count", "2", "--seed", "5"}, "bvh", 2);
}

TEST_F(MuglClientTest, SmplxMatchesSampleWithOneFilePerPerson) {
  // Class 19 has two people: two files per motion; both up axes, both frames.
  ExpectSameFilesAsSample(
      {"--class", "class_019", "--count", "2", "--seed", "5", "--upsample"},
      "smplx", 4);
  ExpectSameFilesAsSample({"--class", "class_001", "--count", "2", "--seed",
                           "5", "--frame", "y-up", "--smplx-up", "y"},
                          "smplx", 2);
}

TEST_F(MuglClientTest, SmplxRefusesNoRotationsAndBodyModelElsewhere) {
  CommandResult result =
      Client({"generate", "--class", "1", "--format", "smplx", "--no-rotations",
              "--out", *dir_ + "/smplx-none"});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("SMPL-X parameters are rotations"),
            std::string::npos)
      << result.err;
  result =
      Client({"generate", "--class", "1", "--format", "json", "--body-model",
              "/nonexistent.npz", "--out", *dir_ + "/smplx-none"});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("only --format smplx, gltf and glb"),
            std::string::npos)
      << result.err;
  result =
      Client({"generate", "--class", "1", "--format", "smplx", "--body-model",
              *dir_ + "/missing.npz", "--out", *dir_ + "/smplx-none"});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("missing.npz"), std::string::npos) << result.err;
  EXPECT_TRUE(ListFiles(*dir_ + "/smplx-none").empty());
}

// With the user's body model: the same files from both programs, fitted betas
// in them (the synthetic model stands in for SMPLX_NEUTRAL.npz), the fit
// reported on stderr.
TEST_F(MuglClientTest, SmplxWithBodyModelMatchesSample) {
  const std::string model = *dir_ + "/SMPLX_SYNTHETIC.npz";
  ASSERT_TRUE(
      WriteFileAtomically(model, testing::SyntheticSmplxModelNpz(3)).ok());
  ExpectSameFilesAsSample({"--class", "class_019", "--count", "1", "--seed",
                           "5", "--body-model", model, "--num-betas", "8"},
                          "smplx", 2);
  const std::string out = *dir_ + "/smplx-body";
  CommandResult result =
      Client({"generate", "--class", "class_001", "--seed", "5", "--format",
              "smplx", "--body-model", model, "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("10 betas fitted to the checkpoint's rest joints"),
            std::string::npos)
      << result.err;
  const std::vector<std::string> names = ListFiles(out);
  ASSERT_EQ(names.size(), 1u);
  absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> npz =
      ReadNpz(out + "/" + names[0]);
  ASSERT_TRUE(npz.ok()) << npz.status();
  EXPECT_EQ(npz->at("betas").shape, (std::vector<int64_t>{10}));
  absl::StatusOr<std::string> meta =
      NpyUnicodeScalarAsUtf8(npz->at("mugl_metadata"));
  ASSERT_TRUE(meta.ok());
  const nlohmann::json parsed = nlohmann::json::parse(*meta);
  EXPECT_EQ(parsed["betas_fitted"], true);
  EXPECT_TRUE(parsed["fit_rms_m"].is_number());
}

TEST_F(MuglClientTest, BadBodyModelIsRefusedBeforeAnyCall) {
  const std::string model = *dir_ + "/SMPLX_BROKEN.npz";
  std::vector<std::pair<std::string, std::string>> arrays =
      testing::SyntheticSmplxArrays(3);
  for (auto& [name, bytes] : arrays) {
    if (name == "shapedirs") {
      const float one = 1;
      bytes = SerializeNpy("<f4", {1}, &one, sizeof(one));
    }
  }
  ASSERT_TRUE(
      WriteFileAtomically(model, testing::SyntheticNpz(arrays, false)).ok());
  const std::string out = *dir_ + "/smplx-broken";
  CommandResult result = Client({"generate", "--class", "class_001", "--format",
                                 "glb", "--body-model", model, "--out", out});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_NE(result.err.find("SMPLX_BROKEN.npz"), std::string::npos)
      << result.err;
  EXPECT_NE(result.err.find("shapedirs"), std::string::npos) << result.err;
  EXPECT_TRUE(ListFiles(out).empty());
  CommandResult sample = RunCommand(
      {BuiltTool("tools/mugl-sample"), "--checkpoint", *checkpoint_, "--class",
       "class_001", "--format", "smplx", "--body-model", model, "--out", out});
  EXPECT_NE(sample.exit_code, 0);
  EXPECT_NE(sample.err.find("shapedirs"), std::string::npos) << sample.err;
  EXPECT_TRUE(ListFiles(out).empty());
}

TEST_F(MuglClientTest, HtmlMatchesSample) {
  ExpectSameFilesAsSample(
      {"--class", "class_050", "--count", "1", "--seed", "3"}, "html", 1);
}

TEST_F(MuglClientTest, ServerPicksTheSeedWhenNoneIsGiven) {
  const std::string out = *dir_ + "/picked";
  CommandResult result = Client({"generate", "--class", "0", "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("the server picked seed"), std::string::npos);
  EXPECT_EQ(ListFiles(out).size(), 1u);
}

TEST_F(MuglClientTest, UnknownClassSuggestsTheClosestAndExits3) {
  CommandResult result =
      Client({"generate", "--class", "clas_003", "--out", *dir_ + "/none"});
  EXPECT_EQ(result.exit_code, 3);
  EXPECT_NE(result.err.find("did you mean \"class_003\""), std::string::npos)
      << result.err;
  EXPECT_NE(result.err.find("the server says: class_name"), std::string::npos)
      << result.err;
  EXPECT_TRUE(ListFiles(*dir_ + "/none").empty());
}

TEST_F(MuglClientTest, PrintsEachPathWrittenInOrderAndNothingElse) {
  const std::string out = *dir_ + "/in-order";
  CommandResult result = Client({"generate", "--class", "class_003", "--count",
                                 "3", "--seed", "7", "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.err, "");
  const std::vector<std::string> names = ListFiles(out);
  ASSERT_EQ(names.size(), 3u);
  std::string expected;
  for (const std::string& name : names) {
    absl::StrAppend(&expected, out, "/", name, "\n");
  }
  EXPECT_EQ(result.out, expected);
}

TEST_F(MuglClientTest, PickedSeedIsTheOneInTheFileNames) {
  const std::string out = *dir_ + "/picked-named";
  CommandResult result = Client({"generate", "--class", "0", "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const std::string prefix = "mugl-client: the server picked seed ";
  ASSERT_EQ(result.err.rfind(prefix, 0), 0u) << result.err;
  const std::string seed = result.err.substr(
      prefix.size(), result.err.find(' ', prefix.size()) - prefix.size());
  EXPECT_EQ(result.err, absl::StrCat(prefix, seed, " (pass --seed ", seed,
                                     " to repeat)\n"));
  const std::vector<std::string> names = ListFiles(out);
  ASSERT_EQ(names.size(), 1u);
  EXPECT_NE(names[0].find(absl::StrCat("_seed", seed, "_")), std::string::npos)
      << names[0];
}

TEST_F(MuglClientTest, UnknownClassSaysWhatEachSideKnowsOnTwoLines) {
  CommandResult result =
      Client({"generate", "--class", " clas_003 ", "--out", *dir_ + "/none"});
  EXPECT_EQ(result.exit_code, 3);
  EXPECT_EQ(result.out, "");
  const std::vector<std::string> lines = absl::StrSplit(result.err, '\n');
  ASSERT_EQ(lines.size(), 3u) << result.err;  // two lines, then ""
  EXPECT_TRUE(absl::StartsWith(
      lines[0],
      "mugl-client: --class: no class is called \"clas_003\"; did you mean "
      "\"class_003\""))
      << lines[0];
  EXPECT_TRUE(absl::EndsWith(lines[0], " (mugl-client actions lists them all)"))
      << lines[0];
  EXPECT_TRUE(
      absl::StartsWith(lines[1], "mugl-client: the server says: class_name"))
      << lines[1];
  EXPECT_EQ(lines[2], "");
}

TEST_F(MuglClientTest, UnknownClassIdSaysItIsOutOfRangeThenWhatTheServerSays) {
  CommandResult result =
      Client({"generate", "--class", "120", "--out", *dir_ + "/none"});
  EXPECT_EQ(result.exit_code, 3);
  EXPECT_EQ(result.out, "");
  EXPECT_EQ(result.err.rfind("mugl-client: --class", 0), 0u) << result.err;
  EXPECT_NE(result.err.find("\nmugl-client: the server says: "),
            std::string::npos)
      << result.err;
}

TEST_F(MuglClientTest, BadRequestsExit3) {
  CommandResult id = Client({"generate", "--class", "120", "--out", *dir_});
  EXPECT_EQ(id.exit_code, 3) << id.err;
  EXPECT_NE(id.err.find("out of range"), std::string::npos) << id.err;
  CommandResult count =
      Client({"generate", "--class", "1", "--count", "300", "--out", *dir_});
  EXPECT_EQ(count.exit_code, 3) << count.err;
  EXPECT_NE(count.err.find("count"), std::string::npos) << count.err;
  CommandResult viewpoint =
      Client({"generate", "--class", "1", "--viewpoint", "9", "--out", *dir_});
  EXPECT_EQ(viewpoint.exit_code, 3) << viewpoint.err;
  EXPECT_NE(viewpoint.err.find("viewpoint"), std::string::npos)
      << viewpoint.err;
}

TEST_F(MuglClientTest, UsageErrorsExit2) {
  EXPECT_EQ(Client({"generate", "--class", "1", "--format", "fbx"}).exit_code,
            2);
  CommandResult bvh =
      Client({"generate", "--class", "1", "--format", "bvh", "--no-rotations"});
  EXPECT_EQ(bvh.exit_code, 2);
  EXPECT_NE(bvh.err.find("BVH"), std::string::npos) << bvh.err;
  EXPECT_EQ(Client({}).exit_code, 2);
  EXPECT_EQ(Client({"frobnicate"}).exit_code, 2);
  CommandResult help = Client({"--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("Exit codes"), std::string::npos);
}

TEST_F(MuglClientTest, CountOutOfRangeIsAUsageError) {
  for (const char* count : {"0", "-1", "1048577"}) {
    CommandResult result = Client({"generate", "--class", "1", "--count", count,
                                   "--out", *dir_ + "/none"});
    EXPECT_EQ(result.exit_code, 2) << count << ": " << result.err;
    EXPECT_EQ(result.out, "") << count;
  }
  EXPECT_TRUE(ListFiles(*dir_ + "/none").empty());
}

TEST_F(MuglClientTest, EmptyClassIsAUsageError) {
  CommandResult result = Client({"generate", "--class", "", "--out", *dir_});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.err, "mugl-client: --class: give a class id or name\n");
  EXPECT_EQ(result.out, "");
}

TEST_F(MuglClientTest, UsageErrorsAreFoundBeforeTheServerIsAsked) {
  // Nothing listens there: a usage error must not depend on the server.
  const std::string nowhere = absl::StrCat("127.0.0.1:", UnusedPort());
  CommandResult bvh =
      Client({"generate", "--class", "1", "--format", "bvh", "--no-rotations"},
             nowhere);
  EXPECT_EQ(bvh.exit_code, 2);
  EXPECT_EQ(bvh.err,
            "mugl-client: --no-rotations: BVH files are made of rotations; "
            "leave it out with --format bvh\n");
  CommandResult ca = Client({"--ca-cert", *dir_ + "/no-such-ca.pem", "generate",
                             "--class", "1", "--out", *dir_},
                            nowhere);
  EXPECT_EQ(ca.exit_code, 2) << ca.err;
  EXPECT_EQ(ca.err.rfind("mugl-client: ", 0), 0u) << ca.err;
  EXPECT_EQ(ca.err.find("cannot reach"), std::string::npos) << ca.err;
}

TEST_F(MuglClientTest, UnwritableOutputExits1AndPrintsNoPath) {
  const std::string file = *dir_ + "/a-file";
  {
    FILE* f = fopen(file.c_str(), "w");
    ASSERT_NE(f, nullptr);
    fclose(f);
  }
  CommandResult result = Client(
      {"generate", "--class", "1", "--seed", "3", "--out", file + "/sub"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_EQ(result.err.rfind("mugl-client: cannot write the files: ", 0), 0u)
      << result.err;
  EXPECT_EQ(result.out, "");
}

TEST_F(MuglClientTest, ServerDownExits4AndPrintsOneLine) {
  const std::string nowhere = absl::StrCat("127.0.0.1:", UnusedPort());
  CommandResult generate =
      Client({"generate", "--class", "1", "--out", *dir_ + "/none"}, nowhere);
  EXPECT_EQ(generate.exit_code, 4);
  EXPECT_EQ(generate.out, "");
  EXPECT_EQ(
      generate.err.rfind("mugl-client: cannot reach a server at " + nowhere, 0),
      0u)
      << generate.err;
  EXPECT_EQ(generate.err.find('\n'), generate.err.size() - 1) << generate.err;
}

TEST_F(MuglClientTest, ServerDownExits4) {
  const std::string nowhere = absl::StrCat("127.0.0.1:", UnusedPort());
  CommandResult generate =
      Client({"generate", "--class", "1", "--out", *dir_}, nowhere);
  EXPECT_EQ(generate.exit_code, 4);
  EXPECT_NE(generate.err.find("cannot reach a server at " + nowhere),
            std::string::npos)
      << generate.err;
  EXPECT_EQ(Client({"health"}, nowhere).exit_code, 4);
  EXPECT_EQ(Client({"actions"}, nowhere).exit_code, 4);
}

TEST_F(MuglClientTest, TinyDeadlineExits6) {
  CommandResult result =
      Client({"--deadline", "0.0002", "generate", "--class", "1", "--count",
              "256", "--upsample", "--out", *dir_ + "/late"});
  EXPECT_EQ(result.exit_code, 6) << result.err;
  EXPECT_NE(result.err.find("deadline"), std::string::npos) << result.err;
}

TEST_F(MuglClientTest, AdminTokenIsChecked) {
  const std::vector<std::string> load = {"--admin-target", AdminTarget(),
                                         "load-checkpoint", *checkpoint_};
  std::vector<std::string> wrong = load;
  wrong.insert(wrong.end(), {"--token", "wrong"});
  CommandResult bad = Client(wrong);
  EXPECT_EQ(bad.exit_code, 7);
  EXPECT_NE(bad.err.find("token"), std::string::npos) << bad.err;
  EXPECT_EQ(Client(load).exit_code, 7);  // no token at all

  const std::string token_file = *dir_ + "/token";
  {
    FILE* f = fopen(token_file.c_str(), "w");
    fprintf(f, "%s\n", kToken);
    fclose(f);
  }
  std::vector<std::string> good = load;
  good.insert(good.end(), {"--token-file", token_file});
  CommandResult ok = Client(good);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("loaded v1"), std::string::npos) << ok.out;

  std::vector<std::string> missing = {"--admin-target",  AdminTarget(),
                                      "load-checkpoint", *dir_ + "/none.mugl",
                                      "--token",         kToken};
  CommandResult absent = Client(missing);
  EXPECT_EQ(absent.exit_code, 3) << absent.err;
  EXPECT_NE(absent.err.find("keeps serving"), std::string::npos);

  // The admin service is not on the main port.
  std::vector<std::string> wrong_port = {"--admin-target",  Target(),
                                         "load-checkpoint", *checkpoint_,
                                         "--token",         kToken};
  CommandResult on_main_port = Client(wrong_port);
  EXPECT_NE(on_main_port.exit_code, 0);
  EXPECT_NE(
      on_main_port.err.find("\nmugl-client: (the admin service has its own "
                            "port; see --admin-target)\n"),
      std::string::npos)
      << on_main_port.err;
}

TEST_F(MuglClientTest, ActionsInfoHealth) {
  CommandResult actions = Client({"actions"});
  ASSERT_EQ(actions.exit_code, 0) << actions.err;
  EXPECT_NE(actions.out.find("class_000"), std::string::npos);
  EXPECT_NE(actions.out.find("120 classes of model v1"), std::string::npos);

  CommandResult json = Client({"actions", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  nlohmann::json parsed = nlohmann::json::parse(json.out);
  ASSERT_EQ(parsed["actions"].size(), 120u);
  EXPECT_EQ(parsed["actions"][19]["num_people"], 2);
  EXPECT_EQ(parsed["model_version"], "v1");

  CommandResult info = Client({"info"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("model_version      v1"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("random"), std::string::npos);
  CommandResult info_json = Client({"info", "--json"});
  ASSERT_EQ(info_json.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(info_json.out)["joint_names"].size(), 24u);

  CommandResult health = Client({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_EQ(health.out, "SERVING\n");
  CommandResult service =
      Client({"health", "--service", "mugl.v1.NoSuchService"});
  EXPECT_EQ(service.exit_code, 3) << service.out << service.err;
  EXPECT_EQ(service.err, absl::StrCat("mugl-client: the server at ", Target(),
                                      " has no service called "
                                      "\"mugl.v1.NoSuchService\"\n"));
}

// --- timeline --------------------------------------------------------------
// Classes 19 and 55 have two people in the synthetic table, 3 and 42 one.

TEST_F(MuglClientTest, TimelineJsonMatchesSample) {
  // Two-person segments by name, seconds, own length and frames.
  ExpectSameTimelineAsSample(
      {"--segment", "class_019:4s", "--segment", "CLASS_055", "--segment",
       "class_019:2.5", "--segment", "55:30f", "--seed", "7"},
      "json", {"timeline_seed7.json", "timeline_seed7.segments.json"});
}

TEST_F(MuglClientTest, TimelineMixedPeopleUpsampledJsonMatchesSample) {
  ExpectSameTimelineAsSample(
      {"--segment", "class_003:2s", "--segment", "class_055:3s", "--segment",
       "42:20f", "--seed", "11", "--upsample", "--viewpoint", "1", "--frame",
       "y-up"},
      "json", {"timeline_seed11.json", "timeline_seed11.segments.json"});
}

TEST_F(MuglClientTest, TimelineGlbMatchesSample) {
  ExpectSameTimelineAsSample(
      {"--segment", "class_003:2s", "--segment", "class_019", "--segment",
       "42:1.5s", "--seed", "5", "--upsample"},
      "glb", {"timeline_seed5.glb", "timeline_seed5.segments.json"});
  ExpectSameTimelineAsSample(
      {"--segment", "class_003:2s", "--segment", "42", "--seed", "5"}, "glb",
      {"timeline_seed5.glb", "timeline_seed5.segments.json"});
}

TEST_F(MuglClientTest, TimelineSmplxMatchesSampleWithOneFilePerPerson) {
  ExpectSameTimelineAsSample(
      {"--segment", "class_019:3s", "--segment", "class_003:2s", "--seed", "9",
       "--upsample"},
      "smplx",
      {"timeline_seed9.segments.json", "timeline_seed9_p1.npz",
       "timeline_seed9_p2.npz"});
  ExpectSameTimelineAsSample(
      {"--segment", "class_003:2s", "--segment", "class_042:2s", "--seed", "9",
       "--smplx-up", "y"},
      "smplx", {"timeline_seed9.npz", "timeline_seed9.segments.json"});
}

TEST_F(MuglClientTest, TimelineSegmentsFileSaysWhereEachSegmentIs) {
  const std::string out = *dir_ + "/tl-segments";
  CommandResult result = Client({"timeline", "--segment", "class_019:4s",
                                 "--segment", "3", "--segment", "Class_055:30f",
                                 "--seed", "7", "--upsample", "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.out, absl::StrCat(out, "/timeline_seed7.json\n", out,
                                     "/timeline_seed7.segments.json\n"));
  absl::StatusOr<std::string> text =
      ReadWholeFile(out + "/timeline_seed7.segments.json");
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(text->rfind("{\"schema\":\"mugl.timeline_segments.v1\",\"seed\":7,"
                        "\"fps\":30.0,",
                        0),
            0u)
      << *text;
  EXPECT_EQ(text->back(), '\n');
  const nlohmann::json segments = nlohmann::json::parse(*text);
  const nlohmann::json motion =
      nlohmann::json::parse(*ReadWholeFile(out + "/timeline_seed7.json"));
  EXPECT_EQ(segments["fps"], 30.0);
  EXPECT_EQ(segments["total_frames"], motion["num_frames"]);
  ASSERT_EQ(segments["segments"].size(), 3u);
  const int ids[] = {19, 3, 55};
  int next = 0;
  for (int s = 0; s < 3; ++s) {
    const nlohmann::json& range = segments["segments"][s];
    EXPECT_EQ(range["class_id"], ids[s]);
    EXPECT_EQ(range["class_name"], absl::StrFormat("class_%03d", ids[s]));
    EXPECT_EQ(range["first_frame"], next);
    next += range["num_frames"].get<int>();
  }
  EXPECT_EQ(next, segments["total_frames"]);
  EXPECT_EQ(segments["segments"][0]["num_frames"], 120);  // 4 s at 30 fps
  EXPECT_EQ(segments["segments"][2]["num_frames"], 30);
  EXPECT_EQ(motion["num_people"], 2);
}

TEST_F(MuglClientTest, TimelineServerPicksTheSeedWhenNoneIsGiven) {
  const std::string out = *dir_ + "/tl-picked";
  CommandResult result =
      Client({"timeline", "--segment", "class_003:1s", "--out", out});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const std::string prefix = "mugl-client: the server picked seed ";
  ASSERT_EQ(result.err.rfind(prefix, 0), 0u) << result.err;
  const std::string seed = result.err.substr(
      prefix.size(), result.err.find(' ', prefix.size()) - prefix.size());
  EXPECT_EQ(ListFiles(out),
            (std::vector<std::string>{
                absl::StrCat("timeline_seed", seed, ".json"),
                absl::StrCat("timeline_seed", seed, ".segments.json")}));
}

TEST_F(MuglClientTest, TimelineMalformedSegmentIsAUsageErrorNamingIt) {
  const std::string out = *dir_ + "/tl-malformed";
  for (const char* bad :
       {"class_003:3x", "class_003:", ":2s", "class_003:0s", "class_003:-1s"}) {
    CommandResult result =
        Client({"timeline", "--segment", "class_019:2s", "--segment", bad,
                "--seed", "3", "--out", out});
    EXPECT_EQ(result.exit_code, 2) << bad << ": " << result.err;
    EXPECT_EQ(result.err.rfind(
                  absl::StrCat("mugl-client: --segment \"", bad, "\": "), 0),
              0u)
        << result.err;
    EXPECT_EQ(result.out, "");
  }
  CommandResult none = Client({"timeline", "--seed", "3", "--out", out});
  EXPECT_EQ(none.exit_code, 2) << none.err;
  EXPECT_TRUE(ListFiles(out).empty());

  CommandResult sample =
      RunCommand({BuiltTool("tools/mugl-sample"), "--checkpoint", *checkpoint_,
                  "--segment", "class_003:3x", "--out", out});
  EXPECT_NE(sample.exit_code, 0);
  EXPECT_NE(sample.err.find("--segment \"class_003:3x\""), std::string::npos)
      << sample.err;
  EXPECT_TRUE(ListFiles(out).empty());
}

TEST_F(MuglClientTest, TimelineUnknownClassSuggestsTheClosestAndExits3) {
  const std::string out = *dir_ + "/tl-unknown";
  CommandResult result =
      Client({"timeline", "--segment", "class_019:2s", "--segment",
              "clas_003:2s", "--seed", "3", "--out", out});
  EXPECT_EQ(result.exit_code, 3) << result.err;
  EXPECT_EQ(result.err.rfind("mugl-client: --segment \"clas_003:2s\": no "
                             "class is called \"clas_003\"; did you mean "
                             "\"class_003\"",
                             0),
            0u)
      << result.err;
  EXPECT_NE(result.err.find("the server says: segments[1].class_name"),
            std::string::npos)
      << result.err;
  EXPECT_EQ(result.out, "");
  EXPECT_TRUE(ListFiles(out).empty());

  CommandResult sample =
      RunCommand({BuiltTool("tools/mugl-sample"), "--checkpoint", *checkpoint_,
                  "--segment", "clas_003:2s", "--out", out});
  EXPECT_NE(sample.exit_code, 0);
  EXPECT_NE(sample.err.find("class_003"), std::string::npos) << sample.err;
  EXPECT_TRUE(ListFiles(out).empty());
}

TEST_F(MuglClientTest, TimelineTooLongIsRefusedNamingTheSegment) {
  const std::string out = *dir_ + "/tl-long";
  CommandResult result =
      Client({"timeline", "--segment", "class_019:2s", "--segment",
              "class_003:300s", "--seed", "3", "--out", out});
  EXPECT_EQ(result.exit_code, 3) << result.err;
  EXPECT_NE(result.err.find("segments[1].seconds: 300 s is longer than"),
            std::string::npos)
      << result.err;
  EXPECT_NE(result.err.find("\nmugl-client: (segments[1] is --segment "
                            "\"class_003:300s\")\n"),
            std::string::npos)
      << result.err;
  EXPECT_EQ(result.out, "");
  EXPECT_TRUE(ListFiles(out).empty());
}

TEST_F(MuglClientTest, TimelineServerDownExits4) {
  const std::string nowhere = absl::StrCat("127.0.0.1:", UnusedPort());
  CommandResult result = Client(
      {"timeline", "--segment", "1", "--out", *dir_ + "/tl-none"}, nowhere);
  EXPECT_EQ(result.exit_code, 4);
  EXPECT_NE(result.err.find("cannot reach a server at " + nowhere),
            std::string::npos)
      << result.err;
  EXPECT_TRUE(ListFiles(*dir_ + "/tl-none").empty());
}

TEST(MuglClientOtherServersTest, NoModelMeansNotServingAndExit4) {
  auto server = MuglServer::Start(LoopbackOptions(""));
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string target = absl::StrCat("127.0.0.1:", (*server)->port());
  CommandResult health = RunCommand(
      {BuiltTool("client/cli/mugl-client"), "health", "--target", target});
  EXPECT_EQ(health.exit_code, 4);
  EXPECT_EQ(health.out, "NOT_SERVING\n");
  EXPECT_EQ(health.err, absl::StrCat("mugl-client: the server at ", target,
                                     " is up but not serving (no model loaded "
                                     "yet, or shutting down)\n"));
  CommandResult generate =
      RunCommand({BuiltTool("client/cli/mugl-client"), "generate", "--target",
                  target, "--class", "1", "--out", "/tmp"});
  EXPECT_EQ(generate.exit_code, 4);
  EXPECT_NE(generate.err.find("cannot serve now"), std::string::npos)
      << generate.err;
}

TEST(MuglClientOtherServersTest, FullQueueExits5) {
  const std::string dir = NewTempDir("mugl-client-queue-");
  const std::string checkpoint = dir + "/random-v1.mugl";
  ASSERT_TRUE(WriteRandomCheckpoint(checkpoint, "v1", 1).ok());
  ServerOptions options = LoopbackOptions(checkpoint);
  options.scheduler.max_queued_motions = 4;
  auto server = MuglServer::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  CommandResult result =
      RunCommand({BuiltTool("client/cli/mugl-client"), "generate", "--target",
                  absl::StrCat("127.0.0.1:", (*server)->port()), "--class", "1",
                  "--count", "8", "--out", dir + "/out"});
  EXPECT_EQ(result.exit_code, 5) << result.err;
  EXPECT_NE(result.err.find("overloaded"), std::string::npos) << result.err;
}

// Models and versions: a server started with a checkpoint serves it as model
// "mugl" version 1 (its own server: load-checkpoint adds versions).
class MuglClientModelsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(NewTempDir("mugl-client-models-"));
    checkpoint_ = new std::string(*dir_ + "/random-v1.mugl");
    ASSERT_TRUE(WriteRandomCheckpoint(*checkpoint_, "v1", 1).ok());
    ServerOptions options = LoopbackOptions(*checkpoint_);
    options.admin_token = kToken;
    auto server = MuglServer::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = server->release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  static CommandResult Client(std::vector<std::string> args) {
    std::vector<std::string> argv = {
        BuiltTool("client/cli/mugl-client"), "--target",
        absl::StrCat("127.0.0.1:", server_->port()), "--admin-target",
        absl::StrCat("127.0.0.1:", server_->admin_port())};
    argv.insert(argv.end(), args.begin(), args.end());
    return RunCommand(argv);
  }

  static std::string* dir_;
  static std::string* checkpoint_;
  static MuglServer* server_;
};

std::string* MuglClientModelsTest::dir_ = nullptr;
std::string* MuglClientModelsTest::checkpoint_ = nullptr;
MuglServer* MuglClientModelsTest::server_ = nullptr;

TEST_F(MuglClientModelsTest, ModelsListsTheCheckpointAsMuglVersion1) {
  CommandResult models = Client({"models"});
  ASSERT_EQ(models.exit_code, 0) << models.err;
  EXPECT_NE(models.out.find("\nmugl*  1*       AVAILABLE  "), std::string::npos)
      << models.out;
  EXPECT_NE(models.out.find("  v1\n"), std::string::npos) << models.out;
  EXPECT_NE(models.out.find("* = the default model"), std::string::npos);

  CommandResult json = Client({"models", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json parsed = nlohmann::json::parse(json.out);
  EXPECT_EQ(parsed["default_model"], "mugl");
  ASSERT_EQ(parsed["models"].size(), 1u);
  EXPECT_EQ(parsed["models"][0]["name"], "mugl");
  EXPECT_EQ(parsed["models"][0]["versions"][0]["state"],
            "MODEL_VERSION_STATE_AVAILABLE");
  EXPECT_EQ(parsed["models"][0]["versions"][0]["model_version"], "v1");
}

TEST_F(MuglClientModelsTest, PinnedGenerateWritesTheSameFilesAndSaysWhich) {
  const std::string pinned = *dir_ + "/pinned", plain = *dir_ + "/plain";
  CommandResult with =
      Client({"generate", "--class", "3", "--count", "2", "--seed", "5",
              "--model", "mugl", "--model-version", "1", "--out", pinned});
  ASSERT_EQ(with.exit_code, 0) << with.err;
  EXPECT_EQ(with.err,
            "mugl-client: generated by model mugl version 1 (checkpoint v1)\n");
  CommandResult without = Client({"generate", "--class", "3", "--count", "2",
                                  "--seed", "5", "--out", plain});
  ASSERT_EQ(without.exit_code, 0) << without.err;
  EXPECT_EQ(without.err, "");
  const std::vector<std::string> names = ListFiles(pinned);
  ASSERT_EQ(names.size(), 2u);
  ASSERT_EQ(names, ListFiles(plain));
  for (const std::string& name : names) {
    EXPECT_EQ(*ReadWholeFile(pinned + "/" + name),
              *ReadWholeFile(plain + "/" + name));
  }
}

TEST_F(MuglClientModelsTest, WhatIsNotServedExits3AndWritesNothing) {
  const std::string out = *dir_ + "/none";
  CommandResult version = Client(
      {"generate", "--class", "3", "--model-version", "99", "--out", out});
  EXPECT_EQ(version.exit_code, 3) << version.err;
  EXPECT_NE(version.err.find("does not serve the server's default model "
                             "version \"99\""),
            std::string::npos)
      << version.err;
  EXPECT_NE(version.err.find("(mugl-client models lists what it serves)"),
            std::string::npos);
  CommandResult model =
      Client({"generate", "--class", "3", "--model", "nope", "--out", out});
  EXPECT_EQ(model.exit_code, 3) << model.err;
  EXPECT_NE(model.err.find("model \"nope\""), std::string::npos) << model.err;
  EXPECT_TRUE(ListFiles(out).empty());
  EXPECT_EQ(Client({"actions", "--model-version", "99"}).exit_code, 3);
  EXPECT_EQ(Client({"info", "--model", "nope"}).exit_code, 3);
}

TEST_F(MuglClientModelsTest, InfoAndActionsOfAPinnedVersion) {
  CommandResult info =
      Client({"info", "--model", "mugl", "--model-version", "1"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("model              mugl\n"), std::string::npos)
      << info.out;
  EXPECT_NE(info.out.find("version            1\n"), std::string::npos);
  CommandResult actions = Client({"actions", "--model-version", "1"});
  ASSERT_EQ(actions.exit_code, 0) << actions.err;
  EXPECT_NE(actions.out.find("120 classes of model v1 (mugl version 1)"),
            std::string::npos)
      << actions.out;
}

TEST_F(MuglClientModelsTest, LoadCheckpointAddsTheNextVersionOfTheModel) {
  const std::string v2 = *dir_ + "/random-v2.mugl";
  ASSERT_TRUE(WriteRandomCheckpoint(v2, "v2", 2).ok());
  CommandResult load =
      Client({"load-checkpoint", v2, "--model", "mugl", "--token", kToken});
  ASSERT_EQ(load.exit_code, 0) << load.err;
  EXPECT_NE(load.out.find("loaded v2 from "), std::string::npos) << load.out;
  EXPECT_NE(load.out.find(" as model mugl version 2\n"), std::string::npos)
      << load.out;
  CommandResult info = Client({"info", "--model-version", "2"});
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("model_version      v2"), std::string::npos);
}

// TLS on both ports with a self-signed certificate (needs the openssl
// command): --ca-cert trusts it, a plaintext client cannot talk to it.
TEST(MuglClientOtherServersTest, TlsWithACaCertificate) {
  if (RunCommand({"/usr/bin/openssl", "version"}).exit_code != 0) {
    GTEST_SKIP() << "needs /usr/bin/openssl";
  }
  const std::string dir = NewTempDir("mugl-client-tls-");
  const std::string cert = dir + "/cert.pem", key = dir + "/key.pem";
  CommandResult made =
      RunCommand({"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048",
                  "-nodes", "-days", "1", "-subj", "/CN=localhost", "-addext",
                  "subjectAltName=DNS:localhost,IP:127.0.0.1", "-keyout", key,
                  "-out", cert});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string checkpoint = dir + "/random-v1.mugl";
  ASSERT_TRUE(WriteRandomCheckpoint(checkpoint, "v1", 1).ok());
  ServerOptions options = LoopbackOptions(checkpoint);
  options.tls_cert_path = cert;
  options.tls_key_path = key;
  options.admin_token = kToken;
  auto server = MuglServer::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string target = absl::StrCat("127.0.0.1:", (*server)->port());
  const std::string client = BuiltTool("client/cli/mugl-client");

  CommandResult health =
      RunCommand({client, "--target", target, "--ca-cert", cert, "health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_EQ(health.out, "SERVING\n");
  CommandResult by_name =
      RunCommand({client, "--target", target, "--ca-cert", cert,
                  "--tls-server-name", "localhost", "generate", "--class", "2",
                  "--seed", "4", "--out", dir + "/out"});
  EXPECT_EQ(by_name.exit_code, 0) << by_name.err;
  EXPECT_EQ(ListFiles(dir + "/out").size(), 1u);
  CommandResult admin = RunCommand(
      {client, "--admin-target",
       absl::StrCat("127.0.0.1:", (*server)->admin_port()), "--ca-cert", cert,
       "--token", kToken, "load-checkpoint", checkpoint});
  EXPECT_EQ(admin.exit_code, 0) << admin.err;

  CommandResult plaintext = RunCommand({client, "--target", target, "health"});
  EXPECT_EQ(plaintext.exit_code, 4) << plaintext.err;
  // TLS without trusting the certificate.
  CommandResult untrusted =
      RunCommand({client, "--target", target, "--tls", "health"});
  EXPECT_EQ(untrusted.exit_code, 4) << untrusted.err;
}

}  // namespace
}  // namespace mugl::testing
