// Unit tests of mugl-client's model selection: the selector put into the
// requests, the NOT_FOUND message and exit code, and the `models` table.
#include "client/cli/model_selector.h"

#include <gtest/gtest.h>

#include <string>

#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_info_text.h"
#include "mugl/v1/admin.pb.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::client {
namespace {

TEST(ModelSelectorTest, FillsEveryRequestKind) {
  const ModelSelector selector{"mugl", "canary"};
  v1::GenerateRequest generate;
  ApplyModelSelector(selector, &generate);
  EXPECT_EQ(generate.model(), "mugl");
  EXPECT_EQ(generate.model_version(), "canary");
  v1::ListActionsRequest actions;
  ApplyModelSelector(selector, &actions);
  EXPECT_EQ(actions.model_version(), "canary");
  v1::GetModelInfoRequest info;
  ApplyModelSelector(ModelSelector{"", "3"}, &info);
  EXPECT_EQ(info.model(), "");
  EXPECT_EQ(info.model_version(), "3");
}

TEST(ModelSelectorTest, NotFoundSaysWhatIsNotServedAndExits3) {
  const absl::Status failure = ModelCallFailure(
      "Generate", "127.0.0.1:1", ModelSelector{"mugl", "99"},
      grpc::Status(grpc::StatusCode::NOT_FOUND,
                   "model mugl has no version 99; available: 1, 2"));
  EXPECT_EQ(failure.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ExitCodeOf(failure), kExitInvalidArgument);
  EXPECT_EQ(failure.message(),
            "the server at 127.0.0.1:1 does not serve model \"mugl\" version "
            "\"99\": model mugl has no version 99; available: 1, 2 "
            "(mugl-client models lists what it serves)");
  EXPECT_EQ(DescribeSelector(ModelSelector{"other", ""}),
            "the default version of model \"other\"");
  EXPECT_EQ(DescribeSelector(ModelSelector{"", "stable"}),
            "the server's default model version \"stable\"");
  // Other codes are described as before.
  const absl::Status unavailable = ModelCallFailure(
      "Generate", "127.0.0.1:1", ModelSelector{"mugl", "1"},
      grpc::Status(grpc::StatusCode::UNAVAILABLE, "failed to connect"));
  EXPECT_EQ(ExitCodeOf(unavailable), kExitUnavailable);
  EXPECT_NE(unavailable.message().find("cannot reach"), std::string::npos);
}

TEST(ModelsTextTest, OneLinePerVersionWithTheDefaultsMarked) {
  v1::ListModelsResponse response;
  response.set_default_model("mugl");
  v1::ModelStatus* mugl = response.add_models();
  mugl->set_name("mugl");
  mugl->set_default_version(2);
  v1::ModelVersionStatus* one = mugl->add_versions();
  one->set_version(1);
  one->set_state(v1::MODEL_VERSION_STATE_AVAILABLE);
  one->set_model_version("random-v1");
  v1::ModelVersionStatus* two = mugl->add_versions();
  two->set_version(2);
  two->set_state(v1::MODEL_VERSION_STATE_AVAILABLE);
  two->set_model_version("random-v2");
  two->add_labels("stable");
  v1::ModelVersionStatus* three = mugl->add_versions();
  three->set_version(3);
  three->set_state(v1::MODEL_VERSION_STATE_FAILED);
  three->set_error("checksum mismatch");
  (*mugl->mutable_pending_labels())["canary"] = 3;
  v1::ModelStatus* other = response.add_models();
  other->set_name("other");
  other->set_default_version(1);
  v1::ModelVersionStatus* loading = other->add_versions();
  loading->set_version(1);
  loading->set_state(v1::MODEL_VERSION_STATE_LOADING);

  EXPECT_EQ(ModelsText(response),
            "model  version  state      labels  model_version\n"
            "mugl*  1        AVAILABLE  -       random-v1\n"
            "mugl*  2*       AVAILABLE  stable  random-v2\n"
            "mugl*  3        FAILED     -       -              error: "
            "checksum mismatch\n"
            "other  1*       LOADING    -       -\n"
            "mugl: label \"canary\" will name version 3 once it is "
            "available\n"
            "* = the default model; a model's default version (what a "
            "request without --model-version gets)\n");
}

TEST(ModelsTextTest, NoModels) {
  const std::string text = ModelsText(v1::ListModelsResponse());
  EXPECT_NE(text.find("(no models)"), std::string::npos) << text;
  EXPECT_NE(text.find("none: requests must name a model"), std::string::npos);
}

TEST(ModelInfoTextTest, NamesTheModelVersionAndLabels) {
  v1::ModelInfo info;
  info.set_model_version("random-v2");
  info.set_model("mugl");
  info.set_version(2);
  info.add_labels("canary");
  info.add_labels("stable");
  const std::string text = ModelInfoText(info);
  EXPECT_NE(text.find("model              mugl\n"), std::string::npos) << text;
  EXPECT_NE(text.find("version            2\n"), std::string::npos);
  EXPECT_NE(text.find("labels             canary, stable\n"),
            std::string::npos);
  v1::ListActionsResponse actions;
  actions.set_model_version("random-v2");
  actions.set_model("mugl");
  actions.set_version(2);
  EXPECT_NE(ActionsText(actions).find(
                "0 classes of model random-v2 (mugl version 2)\n"),
            std::string::npos);
}

}  // namespace
}  // namespace mugl::client
