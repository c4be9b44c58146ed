#include "model/mugl_net.h"

#include <set>

#include "gtest/gtest.h"

namespace mugl {
namespace {

TEST(MuglNetTest, HasThePublishedStateDictLayout) {
  MuglNet net;
  StateDict weights = net->ExportStateDict();
  EXPECT_EQ(weights.size(), 220u);
  int64_t parameters = 0;
  std::set<std::string> names;
  for (const auto& [name, tensor] : weights) {
    names.insert(name);
    parameters += tensor.numel();  // the published count includes the
                                   // 24 BatchNorm step counters
  }
  EXPECT_EQ(names.size(), weights.size());
  EXPECT_EQ(parameters, 923914);
  EXPECT_TRUE(names.count("encoder1.shortcut.bn.running_var"));
  EXPECT_TRUE(names.count("decode_t2.shortcut.conv.weight"));
  EXPECT_TRUE(names.count("seq_decoder5.bias"));
}

TEST(MuglNetTest, DecodeShapes) {
  torch::NoGradGuard no_grad;
  MuglNet net;
  net->eval();
  const int n = 3;
  auto y = torch::zeros({n, 120});
  y.index_put_({torch::indexing::Slice(), 5}, 1.0);
  DecoderOutput out =
      net->Decode(torch::randn({n, 352}), y, torch::randn({n, 6}));
  EXPECT_EQ(out.hidden.sizes(), (std::vector<int64_t>{n, 352}));
  EXPECT_EQ(out.seq.sizes(), (std::vector<int64_t>{n, 64, 1}));
  EXPECT_EQ(out.rot6d.sizes(), (std::vector<int64_t>{n, 64, 288}));
  EXPECT_EQ(out.root.sizes(), (std::vector<int64_t>{n, 64, 6}));
}

TEST(MuglNetTest, EncodeShapes) {
  torch::NoGradGuard no_grad;
  MuglNet net;
  net->eval();
  const int n = 2;
  EncoderOutput out = net->Encode(
      torch::randn({n, 64, 288}), torch::zeros({n, 120}), torch::randn({n, 6}),
      torch::randn({n, 64, 6}), torch::rand({n, 64, 1}));
  EXPECT_EQ(out.mean.sizes(), (std::vector<int64_t>{n, 352}));
  EXPECT_TRUE((out.variance > 0).all().item<bool>());
}

TEST(MuglNetTest, LoadStateDictRoundTripsAndChecksShapes) {
  MuglNet a, b;
  StateDict weights = a->ExportStateDict();
  ASSERT_TRUE(b->LoadStateDict(weights).ok());
  StateDict again = b->ExportStateDict();
  ASSERT_EQ(again.size(), weights.size());
  for (size_t i = 0; i < weights.size(); ++i) {
    EXPECT_EQ(again[i].first, weights[i].first);
    EXPECT_TRUE(torch::equal(again[i].second, weights[i].second))
        << weights[i].first;
  }

  StateDict wrong_shape = weights;
  wrong_shape[5].second = torch::zeros({7, 7});
  absl::Status status = b->LoadStateDict(wrong_shape);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find(weights[5].first), std::string::npos);

  StateDict missing = weights;
  missing.pop_back();
  EXPECT_EQ(b->LoadStateDict(missing).code(),
            absl::StatusCode::kInvalidArgument);

  StateDict extra = weights;
  extra.emplace_back("not_a_layer.weight", torch::zeros({1}));
  EXPECT_NE(b->LoadStateDict(extra).message().find("not_a_layer"),
            std::string::npos);

  StateDict nan = weights;
  nan[0].second = torch::full_like(nan[0].second, NAN);
  EXPECT_FALSE(b->LoadStateDict(nan).ok());
}

TEST(LengthFromCurveTest, CountsStepsAtOrBelowThreshold) {
  float curve[5] = {0.1f, 0.5f, 0.975f, 0.98f, 0.3f};
  EXPECT_EQ(LengthFromCurve(curve, 5, 0.975f), 4);
  float high[3] = {0.99f, 0.99f, 0.99f};
  EXPECT_EQ(LengthFromCurve(high, 3, 0.975f), 1);
}

}  // namespace
}  // namespace mugl
