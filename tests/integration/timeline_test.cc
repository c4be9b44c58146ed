// GenerateTimeline and POST /v1/timelines:generate against a real server on
// loopback (in-process, port 0): the answer equals the in-process composer's
// (model/timeline_generator.h) bit for bit, twice and under other load; the
// parts concatenate to the whole; segment ranges cover every frame; the
// errors name the segment; a timeline's candidates count against the queue;
// the HTTP edge gives the same motion as JSON or as export files.
#include <httplib.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/timeline_generator.h"
#include "motion/timeline/timeline_spec.h"
#include "server/http/http_json.h"
#include "server/server.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

constexpr char kTimelinePath[] = "/v1/timelines:generate";
constexpr int kTwoPersonClass = 55;  // two people in the synthetic table
constexpr int kOnePersonClass = 3;

struct TimelineResult {
  grpc::Status status;
  std::vector<v1::TimelinePart> parts;
};

TimelineResult CallTimeline(v1::MotionGenerator::Stub& stub,
                            const v1::GenerateTimelineRequest& request,
                            absl::Duration timeout = absl::Seconds(60)) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  TimelineResult result;
  std::unique_ptr<grpc::ClientReader<v1::TimelinePart>> reader =
      stub.GenerateTimeline(&context, request);
  v1::TimelinePart part;
  while (reader->Read(&part)) result.parts.push_back(part);
  result.status = reader->Finish();
  return result;
}

v1::TimelineSegment* AddSegment(v1::GenerateTimelineRequest* request,
                                int class_id, double seconds = 0) {
  v1::TimelineSegment* segment = request->add_segments();
  segment->set_class_id(class_id);
  segment->set_seconds(seconds);
  return segment;
}

v1::GenerateTimelineRequest ThreeSegments(bool upsample) {
  v1::GenerateTimelineRequest request;
  AddSegment(&request, kTwoPersonClass, 4);
  AddSegment(&request, kOnePersonClass);
  AddSegment(&request, kTwoPersonClass, 2.5);
  request.set_seed(7);
  request.set_upsample(upsample);
  request.set_include_rotations(true);
  return request;
}

TimelineSpec SpecOf(const v1::GenerateTimelineRequest& request) {
  TimelineSpec spec;
  for (const v1::TimelineSegment& in : request.segments()) {
    TimelineSegment segment;
    segment.class_id = in.class_id();
    segment.seconds = in.seconds();
    segment.frames = in.frames();
    spec.segments.push_back(segment);
  }
  spec.seed = request.seed();
  spec.viewpoint = request.viewpoint();
  spec.options.upsample = request.upsample();
  spec.options.include_rotations = request.include_rotations();
  spec.options.frame = request.frame() == v1::COORDINATE_FRAME_Y_UP_CENTERED
                           ? CoordinateFrame::kYUpCentered
                           : CoordinateFrame::kCamera;
  return spec;
}

// The parts' frames, concatenated into one message (and the head's fields).
v1::TimelinePart Concatenate(const std::vector<v1::TimelinePart>& parts) {
  v1::TimelinePart whole = parts.front();
  v1::Motion* motion = whole.mutable_motion();
  for (size_t i = 1; i < parts.size(); ++i) {
    const v1::Motion& next = parts[i].motion();
    motion->mutable_joints()->MergeFrom(next.joints());
    motion->mutable_trajectory()->MergeFrom(next.trajectory());
    motion->mutable_rotations()->MergeFrom(next.rotations());
    motion->set_num_frames(motion->num_frames() + next.num_frames());
  }
  return whole;
}

class TimelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> path = RandomCheckpointFile("timeline-v1", 47);
    ASSERT_TRUE(path.ok()) << path.status();
    path_ = *path;
  }
  void Start(int max_queued_motions = 4096) {
    server::ServerOptions options = TestServerOptions(path_);
    options.http_address = "127.0.0.1:0";
    options.scheduler.max_queued_motions = max_queued_motions;
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
  }
  httplib::Result Post(const std::string& body,
                       const std::string& path = kTimelinePath) {
    httplib::Client client("127.0.0.1", server_->http_port());
    client.set_read_timeout(60, 0);
    return client.Post(path.c_str(), body, "application/json");
  }
  // The in-process composer's answer for `request` on the server's model.
  Timeline Expected(const v1::GenerateTimelineRequest& request) {
    const std::shared_ptr<const server::LoadedModel> model =
        server_->registry().Current();
    EXPECT_NE(model, nullptr);
    absl::StatusOr<Timeline> timeline =
        GenerateTimeline(*model->generator, SpecOf(request), TimelineLimits{});
    EXPECT_TRUE(timeline.ok()) << timeline.status();
    return *std::move(timeline);
  }

  std::string path_;
  std::unique_ptr<server::MuglServer> server_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
};

void ExpectSameAsComposer(const v1::TimelinePart& whole,
                          const Timeline& expected) {
  const Motion& m = expected.motion;
  ASSERT_EQ(whole.total_frames(), m.num_frames);
  ASSERT_EQ(whole.motion().num_frames(), m.num_frames);
  EXPECT_EQ(whole.motion().num_people(), m.num_people);
  ASSERT_EQ(static_cast<size_t>(whole.motion().joints_size()), m.joints.size());
  // Bit for bit: the candidates are the same motions whatever their batch.
  for (size_t i = 0; i < m.joints.size(); ++i) {
    ASSERT_EQ(whole.motion().joints(static_cast<int>(i)), m.joints[i]) << i;
  }
  ASSERT_EQ(static_cast<size_t>(whole.motion().rotations_size()),
            m.rotations.size());
  for (size_t i = 0; i < m.rotations.size(); ++i) {
    ASSERT_EQ(whole.motion().rotations(static_cast<int>(i)), m.rotations[i]);
  }
  ASSERT_EQ(static_cast<size_t>(whole.segments_size()),
            expected.segments.size());
  int next = 0;
  for (int s = 0; s < whole.segments_size(); ++s) {
    const v1::TimelineSegmentRange& range = whole.segments(s);
    EXPECT_EQ(range.class_id(), expected.segments[s].class_id);
    EXPECT_EQ(range.first_frame(), next);
    EXPECT_EQ(range.num_frames(), expected.segments[s].num_frames);
    EXPECT_FALSE(range.class_name().empty());
    next += range.num_frames();
  }
  EXPECT_EQ(next, m.num_frames);
}

TEST_F(TimelineTest, GrpcAnswerIsTheComposersBitForBitEveryTime) {
  ASSERT_NO_FATAL_FAILURE(Start());
  for (bool upsample : {false, true}) {
    const v1::GenerateTimelineRequest request = ThreeSegments(upsample);
    const Timeline expected = Expected(request);
    TimelineResult first = CallTimeline(*stub_, request);
    ASSERT_TRUE(first.status.ok()) << first.status.error_message();
    ASSERT_FALSE(first.parts.empty());
    const v1::TimelinePart whole = Concatenate(first.parts);
    ExpectSameAsComposer(whole, expected);
    EXPECT_EQ(whole.motion().num_people(), 2);
    EXPECT_EQ(whole.motion().seed(), 7u);
    EXPECT_EQ(whole.motion().upsampled(), upsample);
    EXPECT_FLOAT_EQ(whole.motion().fps(), upsample ? 30.0f : 7.5f);
    // Durations within one frame of the request.
    const double fps = upsample ? 30 : 7.5;
    EXPECT_NEAR(whole.segments(0).num_frames(), 4 * fps, 1.0);
    EXPECT_NEAR(whole.segments(2).num_frames(), 2.5 * fps, 1.0);

    // The same bytes again, and while other calls keep the batcher busy.
    std::atomic<bool> stop{false};
    std::thread load([&] {
      auto stub = v1::MotionGenerator::NewStub(Connect(server_->port()));
      for (int i = 0; i < 50 && !stop.load(); ++i) {
        Generate(*stub, MakeRequest(kTwoPersonClass, 64, 100 + i));
      }
    });
    TimelineResult again = CallTimeline(*stub_, request);
    stop = true;
    load.join();
    ASSERT_TRUE(again.status.ok()) << again.status.error_message();
    ASSERT_EQ(again.parts.size(), first.parts.size());
    for (size_t i = 0; i < first.parts.size(); ++i) {
      EXPECT_EQ(again.parts[i].SerializeAsString(),
                first.parts[i].SerializeAsString())
          << "part " << i;
    }
  }
}

TEST_F(TimelineTest, LongTimelinesComeInPartsOfAtMost256Frames) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::GenerateTimelineRequest request;
  AddSegment(&request, kTwoPersonClass, 20);
  AddSegment(&request, kOnePersonClass, 20);
  request.set_seed(3);
  request.set_upsample(true);
  TimelineResult result = CallTimeline(*stub_, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_GE(result.parts.size(), 4u);
  int next = 0;
  for (size_t i = 0; i < result.parts.size(); ++i) {
    const v1::TimelinePart& part = result.parts[i];
    EXPECT_EQ(part.first_frame(), next);
    EXPECT_LE(part.motion().num_frames(), 256);
    EXPECT_EQ(part.segments_size(), i == 0 ? 2 : 0);
    EXPECT_TRUE(part.motion().rotations().empty());  // not asked for
    next += part.motion().num_frames();
  }
  EXPECT_EQ(next, result.parts[0].total_frames());
  EXPECT_NEAR(next, 40 * 30, 2);
  ExpectSameAsComposer(Concatenate(result.parts), Expected(request));
}

TEST_F(TimelineTest, BadSegmentsAreNamed) {
  ASSERT_NO_FATAL_FAILURE(Start());
  struct Case {
    std::function<void(v1::GenerateTimelineRequest*)> edit;
    std::string part;
  };
  const Case cases[] = {
      {[](v1::GenerateTimelineRequest* r) { r->clear_segments(); },
       "segments: give at least one segment"},
      {[](v1::GenerateTimelineRequest* r) {
         r->mutable_segments(1)->set_class_name("class_99x");
       },
       "segments[1].class_name: unknown class \"class_99x\""},
      {[](v1::GenerateTimelineRequest* r) {
         r->mutable_segments(2)->set_class_id(120);
       },
       "segments[2].class_id: 120 is out of range"},
      {[](v1::GenerateTimelineRequest* r) {
         r->mutable_segments(0)->set_seconds(-1);
       },
       "segments[0].seconds: -1 is not a positive duration"},
      {[](v1::GenerateTimelineRequest* r) {
         r->mutable_segments(0)->set_frames(10);
       },
       "segments[0].seconds and segments[0].frames: give one of them"},
      {[](v1::GenerateTimelineRequest* r) {
         r->mutable_segments(0)->set_seconds(500);
       },
       "segments[0].seconds: 500 s is longer than"},
      {[](v1::GenerateTimelineRequest* r) {
         for (int i = 0; i < 20; ++i) AddSegment(r, kOnePersonClass, 1);
       },
       "segments: 23 segments, more than the 16"},
      {[](v1::GenerateTimelineRequest* r) { r->set_viewpoint(9); },
       "viewpoint: 9 is out of range"},
  };
  for (const Case& c : cases) {
    v1::GenerateTimelineRequest request = ThreeSegments(false);
    c.edit(&request);
    TimelineResult result = CallTimeline(*stub_, request);
    EXPECT_EQ(result.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.part;
    EXPECT_TRUE(absl::StrContains(result.status.error_message(), c.part))
        << result.status.error_message();
    EXPECT_TRUE(result.parts.empty());
    // The same through HTTP: 400 with the same message.
    std::string body;
    ASSERT_TRUE(server::PrintJson(request, &body).ok());
    httplib::Result res = Post(body);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << c.part;
    EXPECT_TRUE(absl::StrContains(res->body, "INVALID_ARGUMENT")) << res->body;
  }
}

TEST_F(TimelineTest, CandidatesCountAgainstTheQueue) {
  ASSERT_NO_FATAL_FAILURE(Start(/*max_queued_motions=*/40));
  TimelineResult result = CallTimeline(*stub_, ThreeSegments(false));
  EXPECT_EQ(result.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(
      absl::StrContains(result.status.error_message(), "--max_queued_motions"))
      << result.status.error_message();
  // The server still serves.
  StreamResult ok = Generate(*stub_, MakeRequest(kOnePersonClass, 2, 1));
  EXPECT_TRUE(ok.status.ok());
}

TEST_F(TimelineTest, DeadlineEndsTheCall) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::GenerateTimelineRequest request;
  for (int i = 0; i < 16; ++i) AddSegment(&request, kTwoPersonClass, 7);
  TimelineResult result = CallTimeline(*stub_, request, absl::Milliseconds(1));
  EXPECT_EQ(result.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  StreamResult ok = Generate(*stub_, MakeRequest(kOnePersonClass, 2, 1));
  EXPECT_TRUE(ok.status.ok());
}

TEST_F(TimelineTest, HttpGivesTheSameMotionAsJsonOrExportFiles) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const v1::GenerateTimelineRequest request = ThreeSegments(true);
  TimelineResult grpc_result = CallTimeline(*stub_, request);
  ASSERT_TRUE(grpc_result.status.ok());
  const v1::TimelinePart whole = Concatenate(grpc_result.parts);
  std::string body;
  ASSERT_TRUE(server::PrintJson(request, &body).ok());

  httplib::Result res = Post(body);
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body.substr(0, 300);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  v1::TimelinePart parsed;
  ASSERT_TRUE(server::ParseJsonBody(res->body, &parsed).ok());
  EXPECT_EQ(parsed.total_frames(), whole.total_frames());
  ASSERT_EQ(parsed.segments_size(), whole.segments_size());
  for (int s = 0; s < parsed.segments_size(); ++s) {
    EXPECT_EQ(parsed.segments(s).SerializeAsString(),
              whole.segments(s).SerializeAsString());
  }
  // Float for float (the JSON floats read back as the same floats).
  EXPECT_EQ(parsed.motion().SerializeAsString(),
            whole.motion().SerializeAsString());

  // As export files: SMPL-X, two people, zipped, named after the timeline.
  res = Post(body, absl::StrCat(kTimelinePath, "?format=smplx&up=y"));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body.substr(0, 300);
  EXPECT_EQ(res->get_header_value("Content-Disposition"),
            "attachment; filename=\"timeline_seed7.zip\"");
  EXPECT_TRUE(absl::StrContains(res->body, "timeline_seed7_p1.npz"));
  EXPECT_TRUE(absl::StrContains(res->body, "timeline_seed7_p2.npz"));
  res = Post(body, absl::StrCat(kTimelinePath, "?format=glb"));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Disposition"),
            "attachment; filename=\"timeline_seed7.glb\"");
  EXPECT_EQ(res->body.substr(0, 4), "glTF");
  // Refusals of the query.
  res = Post(body, absl::StrCat(kTimelinePath, "?format=gif"));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400);
  res = Post(body, absl::StrCat(kTimelinePath, "?format=json&index=0"));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400);
  EXPECT_TRUE(absl::StrContains(res->body, "a timeline is one motion"));
}

}  // namespace
}  // namespace mugl::testing
