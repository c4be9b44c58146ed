// THE ROUND TRIP: motions distilled from a checkpoint (mugl-sample
// --dataset's data), the same motions written as SMPL-X files by the
// exporter (--format smplx: z-up and y-up, native 7.5 fps and upsampled 30
// fps, with and without a fitted body, and stripped to AMASS's keys),
// converted back by mugl-dataset's engine and by the tool itself: rotations
// (as matrices), roots, masks, lengths and the length curve match the
// distilled file; and a short training run on the converted data makes a
// checkpoint the generator loads and serves.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/body/shape_joints.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/smplx_writer.h"
#include "motion/file_io.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "motion/rotation.h"
#include "tests/common/run_shell.h"
#include "tests/motion/body/synthetic_body_model.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"
#include "train/smplx_dataset.h"
#include "train/smplx_manifest.h"
#include "train/trainer.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;

constexpr int kPerClass = 4;
constexpr uint64_t kSeed = 5;
const std::vector<int> kClasses = {0, 19, 56};  // 19: two people

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/smplx_round_trip_test_" +
                          std::to_string(getpid()) + "_" + name;
  EXPECT_TRUE(EnsureDirectory(dir).ok());
  return dir;
}

const Checkpoint& TeacherCheckpoint() {
  static const Checkpoint* c =
      new Checkpoint(*MakeRandomCheckpoint(SyntheticManifest("teacher"), 3));
  return *c;
}

const Generator& Teacher() {
  static const Generator* g = [] {
    GeneratorOptions options;
    options.num_threads = 1;
    return Generator::Create(TeacherCheckpoint(), options)->release();
  }();
  return *g;
}

const MotionDataset& Distilled() {
  static const MotionDataset* d = [] {
    DistillOptions o;
    o.per_class = kPerClass;
    o.seed = kSeed;
    o.classes = kClasses;
    return new MotionDataset(DistillDataset(Teacher(), o)->train);
  }();
  return *d;
}

// The distilled motions as Motions (sample s = motion c * K + i of the same
// seed), in the camera frame with rotations.
std::vector<Motion> Motions(bool upsample) {
  OutputOptions options;
  options.upsample = upsample;
  std::vector<Motion> all;
  for (int c : kClasses) {
    absl::StatusOr<std::vector<Motion>> m = Teacher().GenerateRequest(
        c, kSeed, kPerClass, 0, options, static_cast<int64_t>(c) * kPerClass);
    EXPECT_TRUE(m.ok()) << m.status();
    for (Motion& motion : *m) all.push_back(std::move(motion));
  }
  return all;
}

ExportContext Context(SmplxUpAxis up = SmplxUpAxis::kZ,
                      std::shared_ptr<const BodyShape> body = nullptr) {
  ExportContext context = *ExportContextFromManifest(Teacher().manifest());
  context.smplx_up = up;
  context.body = std::move(body);
  return context;
}

// An AMASS-like copy of one of our files: only the AMASS keys (no
// mugl_rest_joints, no mugl_metadata, so no up axis and no camera centre).
std::string Foreign(const std::string& npz) {
  absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> arrays =
      ParseNpz(npz, "ours");
  EXPECT_TRUE(arrays.ok()) << arrays.status();
  std::vector<std::pair<std::string, std::string>> keys;
  for (const char* name : {"poses", "trans", "betas", "mocap_frame_rate"}) {
    const NpyArray& a = arrays->at(name);
    keys.push_back(
        {name, SerializeNpy(a.dtype, a.shape, a.data.data(), a.data.size())});
  }
  return *SerializeNpz(keys);
}

// Writes each motion's SMPL-X files into `dir` with the exporter
// (RenderExportFiles, --format smplx) and returns the manifest text.
std::string WriteSmplxFiles(const std::vector<Motion>& motions,
                            const std::string& dir,
                            const ExportContext& context,
                            bool foreign = false) {
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(motions, ExportFormat::kSmplx, context);
  EXPECT_TRUE(files.ok()) << files.status();
  for (const ExportFile& file : *files) {
    EXPECT_TRUE(WriteFileAtomically(dir + "/" + file.name,
                                    foreign ? Foreign(file.bytes) : file.bytes)
                    .ok());
  }
  std::string lines;
  for (const Motion& m : motions) {
    std::string line = Teacher().manifest().class_names[m.class_id];
    for (const std::string& name : SmplxFileNames(m, context)) {
      line += "\t" + name;
    }
    lines += line + "\n";
  }
  return lines;
}

// A synthetic SMPL-X model and the body fitted to the teacher's skeleton.
const SmplxBodyModel& BodyModel() {
  static const SmplxBodyModel* m = new SmplxBodyModel(*ParseSmplxBodyModel(
      testing::SyntheticSmplxModelNpz(4), "synthetic.npz"));
  return *m;
}

std::shared_ptr<const BodyShape> FittedBody() {
  static const std::shared_ptr<const BodyShape> body = [] {
    Skeleton skeleton = Context().skeleton;
    return std::make_shared<const BodyShape>(
        *FitBodyShape(BodyModel(), skeleton, 10));
  }();
  return body;
}

// The converted data against the distilled data, sample by sample.
// With `rest` (the files' rest joints when they are not the checkpoint's)
// the roots are compared as root joints (root + J_0), and mean_pose against
// `rest`; with `relative`, root joints relative to person 1's first frame
// (files placed by --place-at, not by their camera centre).
struct Compare {
  const std::vector<double>* rest = nullptr;
  bool relative = false;
};

void ExpectMatchesDistilled(const MotionDataset& got, double tol,
                            Compare how = {}) {
  const MotionDataset& want = Distilled();
  ASSERT_EQ(got.size, want.size);
  const Manifest& manifest = Teacher().manifest();
  double worst_rot = 0, worst_root = 0;
  for (int64_t s = 0; s < want.size; ++s) {
    SCOPED_TRACE("sample " + std::to_string(s));
    EXPECT_EQ(got.labels[s], want.labels[s]);
    ASSERT_EQ(got.lengths[s], want.lengths[s]);
    const int people = manifest.class_num_people[want.labels[s]];
    for (int t = 0; t < 64; ++t) {
      for (int i = 0; i < 144; ++i) {
        ASSERT_EQ(got.mask[(s * 64 + t) * 144 + i],
                  want.mask[(s * 64 + t) * 144 + i])
            << "frame " << t << " entry " << i;
      }
      EXPECT_FLOAT_EQ(got.seq[s * 64 + t], want.seq[s * 64 + t]);
      if (t >= want.lengths[s]) continue;  // rotations: valid frames only
      for (int p = 0; p < people; ++p) {
        for (int j = 0; j < 24; ++j) {
          const size_t at = (s * 64 + t) * 288 + p * 144 + j * 6;
          float a[9], b[9];
          Rot6dToRotmat(got.rot6d.data() + at, a);  // Gram-Schmidt
          Rot6dToRotmat(want.rot6d.data() + at, b);
          for (int i = 0; i < 9; ++i) {
            worst_rot =
                std::max(worst_rot, static_cast<double>(std::abs(a[i] - b[i])));
          }
        }
        for (int k = 0; k < 3; ++k) {
          const size_t at = (s * 64 + t) * 6 + p * 3 + k;
          const size_t first = s * 64 * 6 + k;  // person 1, frame 0
          double g = got.root[at] + got.mean_pose[s * 144 + p * 72 + k];
          double w = want.root[at] + want.mean_pose[s * 144 + p * 72 + k];
          if (how.relative) {
            g -= got.root[first] + got.mean_pose[s * 144 + k];
            w -= want.root[first] + want.mean_pose[s * 144 + k];
          }
          worst_root = std::max(worst_root, std::abs(g - w));
        }
      }
    }
    for (int p = 0; p < people; ++p) {
      for (int i = 0; i < 72; ++i) {
        EXPECT_FLOAT_EQ(got.mean_pose[s * 144 + p * 72 + i],
                        how.rest != nullptr
                            ? static_cast<float>((*how.rest)[i])
                            : want.mean_pose[s * 144 + p * 72 + i]);
      }
    }
  }
  EXPECT_LT(worst_rot, tol);
  EXPECT_LT(worst_root, tol);
  std::printf("round trip: worst rotation entry %.3g, worst root %.3g m\n",
              worst_rot, worst_root);
}

absl::StatusOr<SmplxDatasetParts> Convert(
    const std::string& dir, const SmplxBodyModel* body_model = nullptr) {
  absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
      ReadSmplxManifest(dir + "/motions.tsv");
  if (!entries.ok()) return entries.status();
  return BuildSmplxDataset(*entries, "motions.tsv",
                           SmplxTargetFromManifest(Teacher().manifest()),
                           body_model, SmplxDatasetOptions{});
}

TEST(SmplxRoundTripTest, NativeFilesConvertBackToTheDistilledData) {
  for (SmplxUpAxis up : {SmplxUpAxis::kZ, SmplxUpAxis::kY}) {
    SCOPED_TRACE(up == SmplxUpAxis::kZ ? "z up" : "y up");
    const std::string dir =
        Dir(up == SmplxUpAxis::kZ ? "native-z" : "native-y");
    const std::vector<Motion> motions = Motions(false);
    ASSERT_EQ(motions.size(), static_cast<size_t>(Distilled().size));
    ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv",
                                    WriteSmplxFiles(motions, dir, Context(up)))
                    .ok());
    absl::StatusOr<SmplxDatasetParts> parts = Convert(dir);
    ASSERT_TRUE(parts.ok()) << parts.status();
    ExpectMatchesDistilled(parts->train, 2e-5);
  }
}

TEST(SmplxRoundTripTest, UpsampledFilesResampleBackToTheNativeFrames) {
  const std::string dir = Dir("upsampled");
  const std::vector<Motion> motions = Motions(true);
  ASSERT_EQ(motions[0].fps, 30.0f);
  ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv",
                                  WriteSmplxFiles(motions, dir, Context()))
                  .ok());
  absl::StatusOr<SmplxDatasetParts> parts = Convert(dir);
  ASSERT_TRUE(parts.ok()) << parts.status();
  ExpectMatchesDistilled(parts->train, 2e-5);
}

TEST(SmplxRoundTripTest, FilesOfAFittedBodyKeepTheMotionsRootJoints) {
  // Our files with a body: its rest joints, the pelvis where the motion's is.
  const std::string dir = Dir("body");
  ASSERT_TRUE(WriteFileAtomically(
                  dir + "/motions.tsv",
                  WriteSmplxFiles(Motions(false), dir,
                                  Context(SmplxUpAxis::kZ, FittedBody())))
                  .ok());
  absl::StatusOr<SmplxDatasetParts> parts = Convert(dir);
  ASSERT_TRUE(parts.ok()) << parts.status();
  Compare how;
  how.rest = &FittedBody()->rest_joints;
  ExpectMatchesDistilled(parts->train, 2e-5, how);

  // J(betas) of mugl-dataset is the fit's own rest joints.
  absl::StatusOr<std::vector<double>> j =
      SmplxShapeJoints(BodyModel(), FittedBody()->betas);
  ASSERT_TRUE(j.ok()) << j.status();
  for (int i = 0; i < 72; ++i) {
    EXPECT_NEAR((*j)[i], FittedBody()->rest_joints[i], 1e-12);
  }

  // The same files as AMASS has them (no rest joints, no metadata): the
  // rest joints come from the body model and the betas; placed by the
  // default, so the roots match relative to person 1's first frame.
  const std::string amass = Dir("amass");
  ASSERT_TRUE(WriteFileAtomically(
                  amass + "/motions.tsv",
                  WriteSmplxFiles(Motions(false), amass,
                                  Context(SmplxUpAxis::kZ, FittedBody()), true))
                  .ok());
  EXPECT_THAT(Convert(amass).status().message(),
              HasSubstr("key 'mugl_rest_joints': missing, and without "
                        "--body-model"));
  absl::StatusOr<SmplxDatasetParts> foreign = Convert(amass, &BodyModel());
  ASSERT_TRUE(foreign.ok()) << foreign.status();
  how.relative = true;
  ExpectMatchesDistilled(foreign->train, 2e-5, how);
  for (int64_t s = 0; s < foreign->train.size; ++s) {
    const bool two =
        Teacher().manifest().class_num_people[foreign->train.labels[s]] == 2;
    const std::array<double, 3>& place =
        two ? kDefaultPlaceTwoPerson : kDefaultPlaceOnePerson;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(foreign->train.root[s * 64 * 6 + k] + (*j)[k], place[k],
                  1e-5);
    }
  }
}

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

TEST(SmplxRoundTripTest, TheToolConvertsAndTheDataTrainsAndServes) {
  const std::string dir = Dir("tool");
  const std::string checkpoint = dir + "/teacher.mugl";
  ASSERT_TRUE(WriteCheckpoint(checkpoint, TeacherCheckpoint()).ok());
  const std::string manifest = WriteSmplxFiles(Motions(false), dir, Context());
  ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv", manifest).ok());
  const std::string tool = std::string(MUGL_BINARY_DIR) + "/tools/mugl-dataset";
  std::string output;
  ASSERT_EQ(
      RunShell(tool + " --manifest " + dir + "/motions.tsv --checkpoint " +
                   checkpoint + " --out " + dir + "/data.h5",
               &output),
      0)
      << output;
  EXPECT_THAT(output, HasSubstr(dir + "/data.h5 (12 samples)"));
  absl::StatusOr<MotionDataset> data = ReadMotionDataset(dir + "/data.h5");
  ASSERT_TRUE(data.ok()) << data.status();
  ExpectMatchesDistilled(*data, 2e-5);

  // A bad line: a clear error naming it, and nothing written.
  // Line 13: a one-person file (line 1's) for a two-person class.
  const std::string one_person_file =
      manifest.substr(0, manifest.find('\n')).substr(manifest.find('\t') + 1);
  ASSERT_EQ(one_person_file.find('\t'), std::string::npos);
  ASSERT_TRUE(WriteFileAtomically(dir + "/bad.tsv", manifest + "class_019\t" +
                                                        one_person_file + "\n")
                  .ok());
  output.clear();
  EXPECT_EQ(RunShell(tool + " --manifest " + dir + "/bad.tsv --checkpoint " +
                         checkpoint + " --out " + dir +
                         "/bad.h5 --held-out-fraction 0.25",
                     &output),
            1);
  EXPECT_THAT(output, HasSubstr("bad.tsv line 13 (class_019): class "
                                "'class_019' is a two-person class, but no "
                                "person-2 file is given"));
  EXPECT_FALSE(Exists(dir + "/bad.h5"));
  EXPECT_FALSE(Exists(dir + "/bad.train.h5"));
  EXPECT_FALSE(Exists(dir + "/bad.heldout.h5"));

  // A short training run on the converted data; its checkpoint serves.
  TrainOptions o;
  o.data_path = dir + "/data.h5";
  o.out_dir = Dir("run");
  o.batch_size = 4;
  o.epochs = 2;
  o.threads = 1;
  o.seed = 11;
  o.save_every = 0;
  o.manifest_from = checkpoint;
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> summary = (*trainer)->Run(nullptr, {});
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->epochs_done, 2);
  absl::StatusOr<std::unique_ptr<Generator>> trained =
      Generator::Load(summary->last_checkpoint);
  ASSERT_TRUE(trained.ok()) << trained.status();
  EXPECT_EQ((*trained)->manifest().provenance.kind, "trained");
  absl::StatusOr<std::vector<Motion>> served =
      (*trained)->GenerateRequest(19, 1, 2, 0, {});
  ASSERT_TRUE(served.ok()) << served.status();
  EXPECT_EQ((*served)[0].num_people, 2);
}

}  // namespace
}  // namespace mugl
