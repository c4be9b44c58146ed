#include "server/ops/log.h"

#include "gtest/gtest.h"

namespace mugl::server {
namespace {

TEST(LogTest, PlainValuesAreBare) {
  EXPECT_EQ(FormatLogFields(LogLevel::kInfo, "model_swapped",
                            {{"version", "v1"}, {"serial", 3}}),
            "level=info event=model_swapped version=v1 serial=3");
}

TEST(LogTest, ValuesWithSpacesQuotesOrControlsAreQuotedAndEscaped) {
  EXPECT_EQ(FormatLogFields(LogLevel::kError, "e",
                            {{"error", "a \"b\" c"},
                             {"path", "x=y"},
                             {"nl", "1\n2"},
                             {"empty", ""},
                             {"ok", false}}),
            "level=error event=e error=\"a \\\"b\\\" c\" path=\"x=y\" "
            "nl=\"1\\n2\" empty=\"\" ok=false");
}

}  // namespace
}  // namespace mugl::server
